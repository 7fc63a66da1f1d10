// The DEM system and its time step. Everything that evolves lives here, in
// one place, so that a checkpoint can write all of it.
#pragma once

#include <array>
#include <cstdint>
#include <stdexcept>
#include <string>
#include <utility>

#include "engine/contact_law.hpp"
#include "engine/contacts.hpp"
#include "engine/energy_ledger.hpp"
#include "engine/fused_step.hpp"
#include "engine/neighbor_list.hpp"
#include "engine/particles.hpp"
#include "engine/servo.hpp"
#include "engine/walls.hpp"

namespace vt {

// A run that went unstable: NaN, or a particle outside the cell.
struct BlowUp : std::runtime_error {
  BlowUp(std::int64_t step, std::int64_t particle_id, const std::string& quantity, double value);
  std::int64_t step, particle_id;
};

// Wall-clock seconds spent in each stage of the step, accumulated; read by
// `run --profile` and `bench`. A clock read costs ~20 ns against ~10^5 ns
// per step, so the timers are always on. The per-particle force sum and the
// integration are one stage: they run fused, block by block.
struct StageTimes {
  double neighbor_build = 0.0, contact_kernel = 0.0, sum_and_integration = 0.0, walls = 0.0,
         output = 0.0;
  // Of the above, the seconds spent in single-thread sections (the serial
  // parts of a rebuild, the walls and servo); the parallel regions entered
  // and the barriers passed (none with one thread: the step then runs
  // outside any region).
  double serial = 0.0;
  std::int64_t steps = 0, parallel_regions = 0, barriers = 0;
  // The steps that fused the sum and the integration into the pair loop
  // (fused_step.hpp): their contact_kernel time holds most of both.
  std::int64_t fused_steps = 0;
  double total() const {
    return neighbor_build + contact_kernel + sum_and_integration + walls + output;
  }
  double serial_fraction() const { return total() > 0.0 ? serial / total() : 0.0; }
  double barriers_per_step() const { return per_step(barriers); }
  double parallel_regions_per_step() const { return per_step(parallel_regions); }
  double per_step(std::int64_t count) const {
    return steps > 0 ? static_cast<double>(count) / static_cast<double>(steps) : 0.0;
  }
  std::array<std::pair<const char*, double>, 5> named() const {
    return {{{"neighbor_build", neighbor_build},
             {"contact_kernel", contact_kernel},
             {"sum_and_integration", sum_and_integration},
             {"walls", walls},
             {"output", output}}};
  }
};

struct Simulation {
  Particles particles;
  Cell cell;
  PairContacts pairs;
  WallContacts wall_contacts;
  NeighborList neighbors;

  Material material;
  ServoParams servo;
  double dt = 0.0;
  double local_damping = 0.0;
  double friction = 0.0;          // sphere-sphere Coulomb coefficient now in force
  double wall_friction = 0.0;
  std::array<double, 3> target_stress{};   // Pa, for stress-controlled walls
  // Compression-positive strain of this step on each strain-rate axis, set
  // by the protocol before each step, and Yade's optional lag.
  std::array<double, 3> strain_increment{};
  double strain_lag = 0.0;
  // Periodic cell: a cap on |L_kk| of the stress-controlled axes, 1/s (0:
  // only the faces' velocity limit, servo.max_velocity).
  double max_strain_rate = 0.0;

  std::int64_t step = 0;
  // Cumulative work and dissipation (energy_ledger.hpp); part of the state.
  EnergyLedger energy;
  StageTimes times;   // diagnostics only, not part of the physical state
  // Whether the step sums and integrates behind the pair loop
  // (fused_step.hpp): the same bits either way.
  StepFusion fusion = StepFusion::by_size;

  // One step: refresh the neighbour lists if needed, contact forces, sums,
  // integration, then the walls react to the forces they felt.
  void advance_one_step();
  // The barriers of a step without a rebuild (see advance_one_step), and
  // those a rebuild adds: its own, and the resizing of the step's sums.
  // A fused step has one more: the wall slots are done before the pair loop.
  static constexpr int kBarriersPerStep = 3;
  static constexpr int kBarriersPerRebuild = NeighborList::kBarriersPerBuild + 1;

 private:
  void move_walls();
  // The walls' motion: the servo on stress-controlled walls, the imposed
  // strain on the others.
  void move_walls_by_servo(const std::array<double, 3>& limit, const std::array<double, 3>& area);
  // A periodic cell must stay longer than the search's cutoff on every axis.
  void check_periodic_box() const;
  // The periodic cell's servo, from this step's contact stress: the stress
  // axes' rates of this step (periodic_cell.hpp).
  void steer_periodic_cell();
  std::array<double, 3> servo_limits() const;
  [[noreturn]] void blow_up() const;
  // Whether this step fuses (`fusion` and whether the slots allow it).
  bool fuses() const;
  StepDissipation dissipation_;   // the step's partial sums (scratch)
  AlignedVector<std::uint8_t> integrated_;  // a fused step's blocks done in the loop (scratch)
};

}  // namespace vt
