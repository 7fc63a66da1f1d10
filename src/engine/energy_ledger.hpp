// The energy ledger (docs/model.md section 7): the work the walls do on the specimen and what
// the normal dashpots, the Coulomb sliders and the local damping dissipate,
// accumulated step by step in the loops that compute them; the kinetic and
// elastic energies are functions of the state, computed when sampled.
//
// Every term pairs a step's force with the displacement centred on that
// step, (x(t+dt) - x(t-dt)) / 2: with leapfrog's half-step velocities that
// is the one choice for which the kinetic energy at the half steps changes
// by exactly the forces' work, so the ledger closes to what the physics
// leaves (terms that telescope over a step), not to a bias of the
// bookkeeping that would grow with every step.
#pragma once

#include <cstddef>

#include "base/aligned_vector.hpp"

namespace vt {

// The cumulative terms, from the start of the run; part of the run's state.
struct EnergyLedger {
  double work_boundary = 0.0;        // J, on the spheres, compressing positive
  double dissipated_viscous = 0.0;   // J, c_n v_n^2 integrated
  double dissipated_friction = 0.0;  // J, mu |F_n| times the slip, and F_t dropped on opening
  double dissipated_damping = 0.0;   // J, removed by Cundall's local damping
  double dissipated_rolling = 0.0;   // J, by the rolling resistance's cap and dashpot
};

// The stress sums of a pair block: f_k d_k and the stiffness, per axis.
constexpr std::size_t kStressSums = 6;

// A step's partial sums, one per block of kBlock consecutive slots or
// particles. The blocks do not depend on the thread count (each thread's
// share is whole blocks), and the step adds them in block order: the ledger
// has the same bits for any thread count, as the state has.
struct StepDissipation {
  static constexpr std::size_t kBlock = 256;
  AlignedVector<double> pair_viscous, pair_friction, wall_viscous, wall_friction, damping;
  // With rolling resistance only (else empty).
  AlignedVector<double> pair_rolling, wall_rolling;
  // In a periodic cell only (else empty), not dissipation but the same
  // kind of block sums: per pair block kStressSums (the contact stress's
  // sum f_k d_k and the affine stiffness sum, per axis: periodic_cell.hpp),
  // per particle block the kinetic sums m u_k^2.
  AlignedVector<double> pair_stress, kinetic;

  static std::size_t blocks(std::size_t items) { return (items + kBlock - 1) / kBlock; }
  // Sizes the blocks for these counts (when they changed), the rolling ones
  // only with `rolling`.
  void fit(std::size_t particles, std::size_t pair_slots, std::size_t wall_slots,
           bool rolling = false, bool periodic = false);
  // Adds this step's blocks, in order, to the ledger.
  void add_to(EnergyLedger& ledger) const;
};

}  // namespace vt
