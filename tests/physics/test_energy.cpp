// Energy conservation of the leapfrog integrator with elastic, frictionless,
// undamped contacts (beta_n = 0, mu = 0, local damping 0).
//
// Why the time-step fraction matters: leapfrog is symplectic, but the contact
// potential V(u) = k u^2 / 2 for u > 0 (zero otherwise) has a jump in V'' at
// u = 0, and a contact switches on and off between steps. Each collision
// therefore changes the energy by O((omega dt)^2) of the colliding pair's
// energy, with a sign set by the entry/exit phases (measured below: rms up to
// 0.14 (omega dt)^2, max 0.25 (omega dt)^2, phase mean ~1e-3 of the rms; the
// constant varies with how t_c / dt falls), where omega dt = 0.69 f for
// two equal spheres (omega = sqrt(k_n / m_bar), dt = f r sqrt(rho / E)).
// A gas drifts by a random walk of such kicks. Measured with the gas below
// (50 spheres, 0.1 m box), over the same 16 ms (58 collisions) the maximum
// relative drift was 5.5e-4 (f = 0.5), 6.8e-5 (f = 0.1), 7.4e-6 (f = 0.05),
// 2.5e-6 (f = 0.02) and 5.2e-7 (f = 0.01): second order (f 0.1 -> 0.01 gives
// 130x). Over 10^4 steps instead: 2.0e-3 (f = 0.5, 601 collisions), 1.3e-4
// (f = 0.1, 130), 2.5e-6 (f = 0.02, 23). A 1e-6 bound over tens of collisions
// therefore needs f = 0.01, which the gas test uses.
#include <gtest/gtest.h>
#include <omp.h>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <numbers>
#include <set>
#include <utility>
#include <vector>

#include "engine/integrator.hpp"
#include "engine/simulation.hpp"
#include "one_thread.hpp"

namespace {

using vt::Vec3;

constexpr double kRadius = 0.01, kDensity = 1000, kYoung = 1e8;

// Small deterministic generator (identical sequence on every platform).
struct SplitMix {
  std::uint64_t state;
  double uniform() {
    std::uint64_t z = (state += 0x9E3779B97F4A7C15ULL);
    z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ULL;
    z = (z ^ (z >> 27)) * 0x94D049BB133111EBULL;
    return static_cast<double>((z ^ (z >> 31)) >> 11) * 0x1.0p-53;
  }
  double normal() {
    const double u = uniform(), v = uniform();
    return std::sqrt(-2.0 * std::log1p(-u)) * std::cos(2.0 * std::numbers::pi * v);
  }
};

vt::Simulation elastic_simulation(std::size_t n, double box) {
  vt::Simulation sim;
  sim.particles.resize(n);
  sim.particles.density = kDensity;
  for (std::size_t i = 0; i < n; ++i) sim.particles.id[i] = static_cast<std::int32_t>(i);
  sim.cell = vt::Cell::cube(box, vt::WallMode::Fixed);
  sim.material.young = kYoung;
  sim.material.wall_young = kYoung;
  sim.material.damping_ratio = 0.0;   // no dashpot
  sim.local_damping = 0.0;            // no Cundall damping
  sim.friction = 0.0;                 // no Coulomb dissipation
  sim.wall_friction = 0.0;
  sim.neighbors = vt::NeighborList(0.2 * kRadius);
  return sim;
}

double elastic_energy(const vt::Simulation& sim, bool& touching) {
  double e = 0.0;
  touching = false;
  for (std::size_t c = 0; c < sim.pairs.size(); ++c)
    if (sim.pairs.overlap[c] > 0.0) {
      e += 0.5 * sim.pairs.normal_stiffness(c) * sim.pairs.overlap[c] * sim.pairs.overlap[c];
      touching = true;
    }
  for (std::size_t c = 0; c < sim.wall_contacts.size(); ++c)
    if (sim.wall_contacts.overlap[c] > 0.0) {
      e += 0.5 * sim.wall_contacts.normal_stiffness(c) * sim.wall_contacts.overlap[c] *
           sim.wall_contacts.overlap[c];
      touching = true;
    }
  return e;
}

struct GasRun {
  double drift_free;      // max |E - E0| / E0 at instants with no contact (exact KE)
  double drift_sync;      // max |E - E0| / E0 at every step, KE from synchronised v
  double final_free;      // signed (E - E0) / E0 at the last contact-free instant
  int pair_collisions, wall_collisions;
  std::int64_t free_samples;
  double max_spin;
};

GasRun run_gas(std::size_t n, double box, double fraction, std::int64_t steps) {
  vt::Simulation sim = elastic_simulation(n, box);
  vt::Particles& p = sim.particles;
  SplitMix rng{20240611};
  // Random non-overlapping positions (gaps of at least 0.02 r), random
  // velocities with 0.3 m/s per component (rms speed about 0.5 m/s).
  for (std::size_t placed = 0; placed < n;) {
    const double lo = 1.01 * kRadius, span = box - 2.0 * lo;
    const Vec3 x(lo + span * rng.uniform(), lo + span * rng.uniform(), lo + span * rng.uniform());
    bool free = true;
    for (std::size_t j = 0; j < placed; ++j)
      if ((p.position(j) - x).norm() < 2.02 * kRadius) free = false;
    if (!free) continue;
    p.set_sphere(placed, x, kRadius);
    p.set_velocity(placed, 0.3 * Vec3(rng.normal(), rng.normal(), rng.normal()));
    ++placed;
  }
  sim.dt = fraction * vt::critical_time_step(p, kYoung);

  auto kinetic = [&](const std::vector<double>& v_before) {
    // Velocities at integer time: the mean of the half steps around it.
    double e = 0.0;
    for (std::size_t i = 0; i < n; ++i) {
      const Vec3 v = 0.5 * (Vec3(v_before[6 * i], v_before[6 * i + 1], v_before[6 * i + 2]) +
                            p.velocity(i));
      const Vec3 w = 0.5 * (Vec3(v_before[6 * i + 3], v_before[6 * i + 4], v_before[6 * i + 5]) +
                            p.spin(i));
      e += 0.5 * p.mass(i) * v.squaredNorm() + 0.5 * p.inertia(i) * w.squaredNorm();
    }
    return e;
  };

  GasRun out{0.0, 0.0, 0.0, 0, 0, 0, 0.0};
  std::vector<double> v_before(6 * n);
  std::set<std::pair<std::int64_t, std::int64_t>> active, now;
  double e0 = -1.0;
  for (std::int64_t k = 0; k < steps; ++k) {
    for (std::size_t i = 0; i < n; ++i) {
      const Vec3 v = p.velocity(i), w = p.spin(i);
      for (int c = 0; c < 3; ++c) {
        v_before[6 * i + c] = v[c];
        v_before[6 * i + 3 + c] = w[c];
      }
    }
    sim.advance_one_step();  // forces at t_k from x(t_k); v -> t_k + dt/2
    bool touching = false;
    const double e = kinetic(v_before) + elastic_energy(sim, touching);
    if (k == 0) {
      EXPECT_FALSE(touching) << "the initial cloud must not overlap";
      e0 = e;
    }
    const double dev = (e - e0) / e0;
    out.drift_sync = std::max(out.drift_sync, std::abs(dev));
    if (!touching) {
      // No force at t_k: v(t_k - dt/2) = v(t_k + dt/2) is the exact velocity.
      out.drift_free = std::max(out.drift_free, std::abs(dev));
      out.final_free = dev;
      ++out.free_samples;
    }
    // Count contact openings: keys of touching slots not touching last step.
    now.clear();
    for (std::size_t c = 0; c < sim.pairs.size(); ++c)
      if (sim.pairs.overlap[c] > 0.0) now.emplace(sim.pairs.a[c], sim.pairs.b[c]);
    for (std::size_t c = 0; c < sim.wall_contacts.size(); ++c)
      if (sim.wall_contacts.overlap[c] > 0.0)
        now.emplace(sim.wall_contacts.particle[c], -1 - sim.wall_contacts.wall[c]);
    for (const auto& key : now)
      if (!active.contains(key)) ++(key.second < 0 ? out.wall_collisions : out.pair_collisions);
    std::swap(active, now);
  }
  for (std::size_t i = 0; i < n; ++i) out.max_spin = std::max(out.max_spin, p.spin(i).norm());
  return out;
}

TEST(Energy, GasInABoxConservesEnergy) {
  const vt_test::OneThread one_thread;
  // 50 spheres (17 % solid fraction) in a 0.1 m box at f = 0.01 for 5 10^4
  // steps (16 ms, ~60 collisions). 10^4 steps at this f would cover only
  // 3 ms and about a dozen collisions, so the run is longer.
  const GasRun run = run_gas(50, 0.1, 0.01, 50000);
  std::printf("[ measured ] gas f=0.01: drift (contact-free instants) %.3e, synchronised %.3e, "
              "final %.3e, %d pair + %d wall collisions, %lld free samples\n",
              run.drift_free, run.drift_sync, run.final_free, run.pair_collisions,
              run.wall_collisions, static_cast<long long>(run.free_samples));
  // The run must actually test collisions, of both kinds.
  EXPECT_GE(run.pair_collisions, 30);
  EXPECT_GE(run.wall_collisions, 10);
  EXPECT_GT(run.free_samples, 1000);
  EXPECT_LT(run.drift_free, 1e-6);
  // The synchronised total also counts instants inside contacts, where
  // leapfrog's v(t) estimate carries an extra bounded O((omega dt)^2) error.
  EXPECT_LT(run.drift_sync, 1e-6);
  // Frictionless contacts exert no torque: spins stay exactly zero.
  EXPECT_EQ(run.max_spin, 0.0);

  // The same gas over the same 16 ms at a ten times coarser step: the 1e-6
  // bound is not vacuous (it fails there), and the drift grows as dt^2, far
  // faster than a first-order error (10x) would.
  const GasRun coarse = run_gas(50, 0.1, 0.1, 5000);
  std::printf("[ measured ] gas f=0.1 (same 16 ms): drift %.3e, ratio to f=0.01 %.1f\n",
              coarse.drift_free, coarse.drift_free / run.drift_free);
  EXPECT_GT(coarse.drift_free, 1e-6);
  EXPECT_GT(coarse.drift_free / run.drift_free, 30.0);
}

// One elastic pair collision at a given sub-step entry phase; returns the
// relative change of kinetic energy (the contact is closed before and after).
double collision_energy_error(double fraction, double phase) {
  vt::Simulation sim = elastic_simulation(2, 1.0);
  vt::Particles& p = sim.particles;
  const Vec3 n = Vec3(2.0, 1.0, -2.0) / 3.0, centre(0.5, 0.5, 0.5);
  const double speed = 0.5;
  p.set_sphere(0, centre - (kRadius + 5e-6) * n, kRadius);
  p.set_sphere(1, centre + (kRadius + 5e-6) * n, kRadius);
  p.set_velocity(0, 0.5 * speed * n);
  p.set_velocity(1, -0.5 * speed * n);
  sim.dt = fraction * vt::critical_time_step(p, kYoung);
  // Shift the start by a fraction of the distance covered in one step, so the
  // contact begins at that phase of a step.
  p.set_position(1, p.position(1) + phase * speed * sim.dt * n);
  auto energy = [&] {
    return 0.5 * p.mass(0) * p.velocity(0).squaredNorm() +
           0.5 * p.mass(1) * p.velocity(1).squaredNorm();
  };
  const double e0 = energy();
  bool started = false;
  for (int k = 0; k < 100000; ++k) {
    sim.advance_one_step();
    const bool touching = sim.pairs.size() == 1 && sim.pairs.overlap[0] > 0.0;
    if (touching) started = true;
    if (started && !touching) break;
  }
  EXPECT_TRUE(started);
  return (energy() - e0) / e0;
}

TEST(Energy, CollisionEnergyErrorIsSecondOrderInTheTimeStep) {
  const vt_test::OneThread one_thread;
  // Why the gas drifts at all, and why f = 0.01 is needed for 1e-6: the
  // energy error of a single elastic collision, over entry phases, is bounded
  // by a constant times (omega dt)^2 and has no systematic sign.
  const double m_bar = 0.5 * kDensity * 4.0 / 3.0 * std::numbers::pi * std::pow(kRadius, 3);
  const double omega = std::sqrt(kYoung * kRadius / m_bar);
  const double dt_cr = kRadius * std::sqrt(kDensity / kYoung);
  const int phases = 32;
  double max_error_coarse = 0.0, max_error_fine = 0.0;
  for (const double f : {0.1, 0.05, 0.02, 0.01}) {
    const double wdt = omega * f * dt_cr;
    double max_error = 0.0, sum = 0.0, sum_sq = 0.0;
    for (int k = 0; k < phases; ++k) {
      const double e = collision_energy_error(f, (k + 0.5) / phases);
      max_error = std::max(max_error, std::abs(e));
      sum += e;
      sum_sq += e * e;
    }
    const double mean = sum / phases, rms = std::sqrt(sum_sq / phases);
    std::printf("[ measured ] collision f=%.2f (omega dt %.4f): max |dE/E| %.3e = %.3f (omega dt)^2, "
                "rms %.3e, phase mean %.3e\n",
                f, wdt, max_error, max_error / (wdt * wdt), rms, mean);
    EXPECT_LT(max_error, 0.5 * wdt * wdt) << "f = " << f;
    EXPECT_LT(std::abs(mean), 0.2 * rms) << "f = " << f << ": systematic heating or cooling";
    if (f == 0.1) max_error_coarse = max_error;
    if (f == 0.01) max_error_fine = max_error;
  }
  // Ten times smaller dt: a first-order error would shrink 10x, this one ~100x.
  EXPECT_GT(max_error_coarse / max_error_fine, 30.0);
}

}  // namespace
