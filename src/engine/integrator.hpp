// Leapfrog integration of translation and rotation with Cundall's local
// non-viscous damping (Yade's NewtonIntegrator).
#pragma once

#include <array>
#include <cstddef>
#include <cstdint>

#include "engine/contacts.hpp"
#include "engine/force_sum.hpp"
#include "engine/particles.hpp"
#include "engine/walls.hpp"

namespace vt {

// dt_cr = min_i r_i sqrt(rho_i / E): the critical step of the stiffest
// sphere-sphere contact, as in Yade's PWaveTimeStep.
double critical_time_step(const Particles& p, double young);

// Hertz-Mindlin's, whose stiffness grows with the overlap: a fifth of the
// Rayleigh time step pi r sqrt(rho / G) / (0.1631 nu + 0.8766), G = E / (2 (1
// + nu)), of the smallest sphere (LIGGGHTS's and Yade's estimate, and the
// fraction LIGGGHTS advises), so that dt_fraction means about the same for
// both laws (a fifth of the Rayleigh step is 1.1 r sqrt(rho / E) at nu =
// 0.3). The test HertzContact.TheCriticalStepIsFarBelowTheMeasuredLimit
// measures the margin.
double hertz_critical_time_step(const Particles& p, double young, double poisson);

// The cell's extent, copied before a step so that the walls may move while
// some threads still integrate; in a periodic cell, the affine field of the
// step: dt L_kk and the box's centre.
struct CellBounds {
  std::array<double, 3> low, high;
  bool periodic = false;
  std::array<double, 3> stretch{}, centre{};
  static CellBounds of(const Cell& cell, double dt = 0.0);
};

// Sums each particle's contact forces and torques (force_sum.hpp), then
// v(t+dt/2) = v(t-dt/2) + a dt, x(t+dt) = x(t) + v(t+dt/2) dt, and the same for
// spins (I = 2/5 m r^2). Each acceleration component is scaled by
// 1 - d sign(a_k v_k), with v_k estimated at time t as v(t-dt/2) + a_k dt/2
// (Yade's cundallDamp2nd). Returns how many particles are not finite or lie
// outside the cell afterwards (0 on a healthy step). Work-shared like the
// contact kernels: inside a parallel region each thread does its share of
// the particles and returns its part of the count. The work local damping
// takes out goes into damping_blocks[k], one per ForceBlock of 256
// particles (the blocks of StepDissipation::damping).
// Periodic (box.periodic): x(t+dt) = x(t) + v dt + dt L (x(t) - centre),
// v the fluctuating velocity, and kinetic_blocks[3k..3k+2] get block k's
// sums m v_k^2 (StepDissipation::kinetic).
// `integrated` (one flag per block, or none): the blocks already done this
// step (fused_step.hpp), left alone.
std::size_t sum_and_integrate(Particles& p, const PairContacts& pc, const WallContacts& wc,
                              const CellBounds& box, double dt, double local_damping,
                              double* damping_blocks, double* kinetic_blocks = nullptr,
                              const std::uint8_t* integrated = nullptr);

// The same for ForceBlock k alone, particles [256 k, 256 (k + 1)), by the
// calling thread whatever its share.
std::size_t sum_and_integrate_block(Particles& p, const PairContacts& pc, const WallContacts& wc,
                                    const CellBounds& box, double dt, double local_damping,
                                    std::size_t k, double* damping_blocks,
                                    double* kinetic_blocks = nullptr);

// The first particle (storage index) that is not finite or has left the cell,
// with the offending quantity's name; for the blow-up report.
struct BadParticle {
  std::size_t index;
  const char* quantity;
  double value;
};
BadParticle find_bad_particle(const Particles& p, const ParticleForces& f, const Cell& cell);

}  // namespace vt
