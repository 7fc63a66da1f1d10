// The Hertz-Mindlin law (docs/model.md section 2.2) against closed forms: a
// head-on impact's duration (Hertz's 2.87 (m*^2 / (R* E*^2 v))^(1/5)) and
// its restitution against the one asked for, Mindlin's tangential stiffness
// 8 G* a at an overlap, the rescale of the stored force on unloading, and
// the critical time step against the stability limit measured on the
// fastest impact the protocol has.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <numbers>

#include "contact_setup.hpp"
#include "engine/contact_kernel.hpp"
#include "engine/integrator.hpp"
#include "engine/simulation.hpp"
#include "one_thread.hpp"

namespace {

using vt::Vec3;
using vt_test::kDensity;
using vt_test::kRadius;
using vt_test::kYoung;
using vt_test::sphere_mass;

constexpr double kPoisson = 0.3;

// E* and R*, m* of two reference spheres.
constexpr double kEStar = kYoung / (2.0 * (1.0 - kPoisson * kPoisson));
constexpr double kGStar = kYoung / (4.0 * (2.0 - kPoisson) * (1.0 + kPoisson));
constexpr double kRStar = 0.5 * kRadius;

vt::Simulation hertz_pair(double damping_ratio) {
  vt::Simulation sim = vt_test::empty_simulation(2, damping_ratio, 1e-3);
  sim.material.hertz_mindlin = true;
  sim.material.poisson = sim.material.wall_poisson = kPoisson;
  return sim;
}

struct Impact {
  double duration, restitution, max_overlap;
  bool blew_up;
};

// Two reference spheres meet head on at relative speed `speed`, with the
// time step `dt`; runs until the contact has opened again.
Impact head_on(double damping_ratio, double speed, double dt) {
  const vt_test::OneThread one_thread;
  vt::Simulation sim = hertz_pair(damping_ratio);
  const Vec3 n = Vec3(2.0, 1.0, 2.0) / 3.0;
  const Vec3 centre(0.5, 0.5, 0.5);
  const double gap = 1e-7;
  sim.particles.set_sphere(0, centre - (kRadius + 0.5 * gap) * n, kRadius);
  sim.particles.set_sphere(1, centre + (kRadius + 0.5 * gap) * n, kRadius);
  sim.particles.set_velocity(0, 0.5 * speed * n);
  sim.particles.set_velocity(1, -0.5 * speed * n);
  sim.dt = dt;
  double u_prev = -gap, t_in = -1.0, t_out = -1.0, u_max = 0.0;
  for (long k = 0; k < 10'000'000 && t_out < 0.0; ++k) {
    try {
      sim.advance_one_step();
    } catch (const vt::BlowUp&) {
      return {0.0, 0.0, u_max, true};
    }
    const double u = sim.pairs.overlap[0];
    if (!(std::abs(u) < kRadius)) return {0.0, 0.0, u_max, true};  // passed through
    u_max = std::max(u_max, u);
    if (u > 0.0 && u_prev <= 0.0) t_in = (k - 1 + u_prev / (u_prev - u)) * dt;
    if (u <= 0.0 && u_prev > 0.0) t_out = (k - 1 + u_prev / (u_prev - u)) * dt;
    u_prev = u;
  }
  const double v_after = (sim.particles.velocity(1) - sim.particles.velocity(0)).dot(n);
  return {t_out - t_in, v_after / speed, u_max, false};
}

double hertz_duration(double speed) {
  const double m_star = 0.5 * sphere_mass(kRadius);
  return 2.87 * std::pow(m_star * m_star / (kRStar * kEStar * kEStar * speed), 0.2);
}

TEST(HertzContact, AnElasticImpactLastsHertzsDurationAndRebounds) {
  for (const double speed : {0.01, 0.1, 1.0}) {
    SCOPED_TRACE(speed);
    const double t_c = hertz_duration(speed);
    const Impact im = head_on(0.0, speed, t_c / 4000.0);
    ASSERT_FALSE(im.blew_up);
    // Hertz's 2.87 is 2.943... rounded: 0.3 % of the closed form.
    EXPECT_NEAR(im.duration / t_c, 1.0, 4e-3);
    EXPECT_NEAR(im.restitution, 1.0, 1e-6);
    // The largest overlap, (15 m* v^2 / (16 E* R*^(1/2)))^(2/5).
    const double m_star = 0.5 * sphere_mass(kRadius);
    EXPECT_NEAR(im.max_overlap / std::pow(15.0 * m_star * speed * speed /
                                              (16.0 * kEStar * std::sqrt(kRStar)), 0.4),
                1.0, 1e-4);
  }
}

TEST(HertzContact, ReboundsAtTheRequestedRestitutionAtAnySpeed) {
  for (const double e : {0.3, 0.5, 0.7, 0.9, 0.95}) {
    for (const double speed : {0.01, 1.0}) {
      SCOPED_TRACE(::testing::Message() << "e = " << e << ", v = " << speed);
      const Impact im = head_on(vt::damping_ratio_of(e), speed, hertz_duration(speed) / 4000.0);
      ASSERT_FALSE(im.blew_up);
      EXPECT_NEAR(im.restitution / e, 1.0, 0.01);
    }
  }
}

// A contact held at overlap u, its spheres then moved apart tangentially by
// small steps: the force grows by 8 G* a per unit of displacement.
TEST(MindlinContact, TangentialStiffnessIsEightGStarA) {
  const vt_test::OneThread one_thread;
  for (const double u : {1e-6, 1e-5, 1e-4}) {
    SCOPED_TRACE(u);
    vt::Simulation sim = hertz_pair(0.0);
    sim.particles.set_sphere(0, {0.5, 0.5, 0.5 - kRadius + 0.5 * u}, kRadius);
    sim.particles.set_sphere(1, {0.5, 0.5, 0.5 + kRadius - 0.5 * u}, kRadius);
    sim.friction = 1.0;
    sim.dt = 1e-6;
    vt_test::rebuild(sim);
    // b slides along x at 1e-3 m/s, a held: 1e-9 m of tangential
    // displacement per step.
    const double v = 1e-3;
    sim.particles.set_velocity(1, {v, 0.0, 0.0});
    vt::compute_pair_forces(sim.pairs, sim.particles, sim.friction, sim.dt);
    const double f1 = sim.pairs.ftx[0];
    vt::compute_pair_forces(sim.pairs, sim.particles, sim.friction, sim.dt);
    const double f2 = sim.pairs.ftx[0];
    // a from the overlap the kernel saw (u itself, to the rounding of the
    // positions).
    EXPECT_NEAR(sim.pairs.overlap[0] / u, 1.0, 1e-9);
    const double a = std::sqrt(kRStar * sim.pairs.overlap[0]);
    EXPECT_NEAR(-(f2 - f1) / (v * sim.dt) / (8.0 * kGStar * a), 1.0, 1e-9);
    EXPECT_NEAR(sim.pairs.tangential_stiffness_now(0) / (8.0 * kGStar * a), 1.0, 1e-12);
  }
}

// On unloading the stored force shrinks with the contact radius, a / a_prev;
// without mindlin_rescale it keeps its value (and the spring then holds more
// energy at the softer stiffness than it was given).
TEST(MindlinContact, TheStoredForceShrinksWithTheContactOnUnloading) {
  const vt_test::OneThread one_thread;
  for (const bool rescale : {true, false}) {
    SCOPED_TRACE(rescale);
    vt::Simulation sim = hertz_pair(0.0);
    sim.material.mindlin_rescale = rescale;
    const double u0 = 4e-5, u1 = 1e-5;
    sim.particles.set_sphere(0, {0.5, 0.5, 0.5 - kRadius + 0.5 * u0}, kRadius);
    sim.particles.set_sphere(1, {0.5, 0.5, 0.5 + kRadius - 0.5 * u0}, kRadius);
    sim.friction = 1.0;
    sim.dt = 1e-6;
    vt_test::rebuild(sim);
    sim.particles.set_velocity(1, {1e-3, 0.0, 0.0});
    vt::compute_pair_forces(sim.pairs, sim.particles, sim.friction, sim.dt);
    const double loaded = sim.pairs.ftx[0];
    // Unload to u1 with no tangential motion.
    sim.particles.set_velocity(1, {0.0, 0.0, 0.0});
    sim.particles.set_sphere(1, {0.5, 0.5, 0.5 + kRadius - u1 + 0.5 * u0}, kRadius);
    vt::compute_pair_forces(sim.pairs, sim.particles, sim.friction, sim.dt);
    EXPECT_NEAR(sim.pairs.ftx[0] / loaded, rescale ? std::sqrt(u1 / u0) : 1.0, 1e-9);
  }
}

// The critical step (a fifth of the Rayleigh step) against the stability
// limit measured on an elastic impact at 1 m/s, the servo's velocity limit:
// the largest dt at which the impact still rebounds at e = 1 within 5 %.
TEST(HertzContact, TheCriticalStepIsFarBelowTheMeasuredLimit) {
  vt::Particles p;
  p.resize(1);
  p.density = kDensity;
  p.set_sphere(0, {0.0, 0.0, 0.0}, kRadius);
  const double dt_cr = vt::hertz_critical_time_step(p, kYoung, kPoisson);
  EXPECT_NEAR(dt_cr, 0.2 * std::numbers::pi * kRadius *
                         std::sqrt(kDensity / (kYoung / (2.0 * (1.0 + kPoisson)))) /
                         (0.1631 * kPoisson + 0.8766),
              1e-18);
  double stable = 0.0, unstable = 1e-3;
  for (int k = 0; k < 30; ++k) {
    const double dt = std::sqrt(stable > 0.0 ? stable * unstable : 1e-7 * unstable);
    const Impact im = head_on(0.0, 1.0, dt);
    (!im.blew_up && std::abs(im.restitution - 1.0) < 0.05 ? stable : unstable) = dt;
  }
  std::printf("[ measured ] Hertz impact at 1 m/s: stable up to dt = %.3g s, the critical step "
              "%.3g s (the default fraction 0.5: %.3g s)\n",
              stable, dt_cr, 0.5 * dt_cr);
  EXPECT_GT(stable, 4.0 * dt_cr);
  // And the default step resolves the impact: e = 1 within 1 %.
  EXPECT_NEAR(head_on(0.0, 1.0, 0.5 * dt_cr).restitution, 1.0, 0.01);
}

}  // namespace
