// The contact law of docs/model.md section 2 checked against closed forms and exact arithmetic:
// the normal spring-dashpot against the damped-oscillator solution (contact
// duration, restitution), the incremental tangential spring against its exact
// increments and the Coulomb cap, the torques against the branch vectors and
// the angular-momentum balance, and the rotation / projection of the stored
// tangential force with the contact plane.
#include <gtest/gtest.h>
#include <omp.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <limits>
#include <numbers>

#include <Eigen/Geometry>

#include "bits.hpp"
#include "contact_setup.hpp"
#include "config/config.hpp"
#include "engine/contact_kernel.hpp"
#include "engine/force_sum.hpp"
#include "engine/integrator.hpp"
#include "engine/simulation.hpp"
#include "one_thread.hpp"
#include "protocol/protocol.hpp"
#include "run/experiment.hpp"
#include "setup/specimen.hpp"

namespace {

using vt::Vec3;

using vt_test::empty_simulation;
using vt_test::kDensity;
using vt_test::kRadius;
using vt_test::kYoung;
using vt_test::rebuild;
using vt_test::sphere_mass;
constexpr double kEps = std::numeric_limits<double>::epsilon();

// ---------------------------------------------------------------------------
// Normal law: head-on impact of two spheres, integrated by the real engine.
// ---------------------------------------------------------------------------

struct Impact {
  double duration;       // s, between the zero crossings of the overlap
  double restitution;    // -v_n(after) / -v_n(before)
  int contact_steps;     // steps with u_n > 0
  double kn, cn, m_bar;  // the contact constants the engine used
};

// Two spheres approach along an oblique axis with relative speed `speed`,
// starting `gap` apart; runs until the contact has opened again.
Impact head_on_impact(double ra, double rb, double beta_n, double speed, double fraction) {
  const vt_test::OneThread one_thread;
  vt::Simulation sim = empty_simulation(2, beta_n, 1e-3);
  const Vec3 n = Vec3(1.0, 2.0, 2.0) / 3.0;  // a -> b
  const Vec3 centre(0.5, 0.5, 0.5);
  const double gap = 2e-6;
  sim.particles.set_sphere(0, centre - (ra + 0.5 * gap) * n, ra);
  sim.particles.set_sphere(1, centre + (rb + 0.5 * gap) * n, rb);
  sim.particles.set_velocity(0, 0.5 * speed * n);
  sim.particles.set_velocity(1, -0.5 * speed * n);
  sim.dt = fraction * vt::critical_time_step(sim.particles, kYoung);
  const double dt = sim.dt;

  const double v_before = (sim.particles.velocity(1) - sim.particles.velocity(0)).dot(n);
  // Overlap at integer times t_k = k dt, as the kernel saw it in step k.
  double u_prev = -gap, t_in = -1.0, t_out = -1.0;
  int steps_in = 0;
  for (int k = 0; k < 200000 && t_out < 0.0; ++k) {
    sim.advance_one_step();
    EXPECT_EQ(sim.pairs.size(), 1u);
    const double u = sim.pairs.overlap[0];
    // Linear interpolation of the crossings: exact on the way in (free
    // flight), O(dt^2) on the way out.
    if (u > 0.0 && u_prev <= 0.0) t_in = (k - 1 + u_prev / (u_prev - u)) * dt;
    if (u > 0.0) ++steps_in;
    if (u <= 0.0 && u_prev > 0.0) t_out = (k - 1 + u_prev / (u_prev - u)) * dt;
    u_prev = u;
  }
  EXPECT_GT(t_in, 0.0);
  EXPECT_GT(t_out, t_in);
  // The contact is open: the half-step velocities are now the final ones.
  const double v_after = (sim.particles.velocity(1) - sim.particles.velocity(0)).dot(n);
  const double ma = sim.particles.mass(0), mb = sim.particles.mass(1);
  return {t_out - t_in, -v_after / v_before, steps_in, sim.pairs.normal_stiffness(0), sim.pairs.normal_damping(0),
          ma * mb / (ma + mb)};
}

struct ClosedForm {
  double duration, restitution;
};

// Linear spring-dashpot k, c = 2 beta sqrt(m k) on the reduced mass m: damping
// ratio zeta = beta, and since the force is not clipped the contact lasts
// exactly half a damped period.
ClosedForm spring_dashpot(double k, double m_bar, double beta_n) {
  const double omega_d = std::sqrt(k / m_bar) * std::sqrt(1.0 - beta_n * beta_n);
  return {std::numbers::pi / omega_d,
          std::exp(-beta_n * std::numbers::pi / std::sqrt(1.0 - beta_n * beta_n))};
}

TEST(ContactLaw, HeadOnImpactMatchesSpringDashpotClosedForm) {
  // 0.1 m/s is far below the wave speed sqrt(E/rho) = 316 m/s (u_n ~ 5e-6 m),
  // and dt = 0.01 dt_cr resolves the contact with ~500 steps.
  const double beta = 0.3;
  const Impact im = head_on_impact(kRadius, kRadius, beta, 0.1, 0.01);
  // Equal spheres: k_n = E r, c_n = 2 beta sqrt(m_bar k_n), m_bar = m / 2.
  EXPECT_NEAR(im.kn, kYoung * kRadius, 1e-12 * kYoung * kRadius);
  EXPECT_NEAR(im.m_bar, 0.5 * sphere_mass(kRadius), 1e-15);
  EXPECT_NEAR(im.cn, 2.0 * beta * std::sqrt(im.m_bar * im.kn), 1e-12 * im.cn);
  const ClosedForm cf = spring_dashpot(im.kn, im.m_bar, beta);
  std::printf("[ measured ] equal spheres beta=0.3: t_c err %.3e, e = %.6f (closed %.6f) err %.3e, "
              "%d contact steps\n",
              im.duration / cf.duration - 1.0, im.restitution, cf.restitution,
              im.restitution / cf.restitution - 1.0, im.contact_steps);
  EXPECT_GT(im.contact_steps, 200);
  EXPECT_NEAR(im.duration / cf.duration, 1.0, 0.01);
  EXPECT_NEAR(im.restitution / cf.restitution, 1.0, 0.01);
}

TEST(ContactLaw, HeadOnImpactWithoutDashpotIsElastic) {
  // beta_n = 0: a pure linear spring, t_c = pi sqrt(m_bar / k), e = 1.
  const Impact im = head_on_impact(kRadius, kRadius, 0.0, 0.1, 0.01);
  EXPECT_EQ(im.cn, 0.0);
  const ClosedForm cf = spring_dashpot(im.kn, im.m_bar, 0.0);
  std::printf("[ measured ] equal spheres beta=0: t_c err %.3e, e - 1 = %.3e\n",
              im.duration / cf.duration - 1.0, im.restitution - 1.0);
  EXPECT_NEAR(im.duration / cf.duration, 1.0, 0.01);
  EXPECT_NEAR(im.restitution, 1.0, 1e-3);
}

TEST(ContactLaw, HeadOnImpactOfUnequalSpheresUsesSeriesStiffnessAndReducedMass) {
  // R_b = 1.5 R_a: k_n = 2 E R_a E R_b / (E R_a + E R_b) and m_bar = m_a m_b /
  // (m_a + m_b) both differ from the equal-sphere values, so a wrong formula
  // on either shows up in the duration and the restitution.
  const double ra = kRadius, rb = 1.5 * kRadius, beta = 0.3;
  const Impact im = head_on_impact(ra, rb, beta, 0.1, 0.01);
  const double k = 2.0 * kYoung * ra * kYoung * rb / (kYoung * ra + kYoung * rb);
  const double ma = sphere_mass(ra), mb = sphere_mass(rb);
  EXPECT_NEAR(im.kn, k, 1e-12 * k);
  EXPECT_NEAR(im.m_bar, ma * mb / (ma + mb), 1e-12 * im.m_bar);
  const ClosedForm cf = spring_dashpot(k, ma * mb / (ma + mb), beta);
  std::printf("[ measured ] unequal spheres beta=0.3: t_c err %.3e, e err %.3e\n",
              im.duration / cf.duration - 1.0, im.restitution / cf.restitution - 1.0);
  EXPECT_NEAR(im.duration / cf.duration, 1.0, 0.01);
  EXPECT_NEAR(im.restitution / cf.restitution, 1.0, 0.01);
}

// ---------------------------------------------------------------------------
// Tangential law against a wall: the kernel alone, positions held fixed.
// ---------------------------------------------------------------------------

TEST(ContactLaw, SlidingOnWallReachesCoulombLimitExactly) {
  vt::Simulation sim = empty_simulation(1, 0.3, 1e-3);
  const double u0 = 1e-5;                     // prescribed overlap with the z-low wall
  const Vec3 pos(0.5, 0.5, kRadius - u0);
  sim.particles.set_sphere(0, pos, kRadius);
  const Vec3 v(0.06, 0.08, 0.0);              // tangential only: v_n = 0, F_n = k_n u_n
  sim.particles.set_velocity(0, v);
  rebuild(sim);
  vt::WallContacts& wc = sim.wall_contacts;
  ASSERT_EQ(wc.size(), 1u);
  ASSERT_EQ(wc.wall[0], 4);                   // only the z-low wall is within the skin
  const double kn = wc.normal_stiffness(0), kt = wc.tangential_stiffness_now(0);
  EXPECT_NEAR(kn, kYoung * kRadius, 1e-12 * kn);   // E_wall = E: k_n = E r
  EXPECT_NEAR(kt, 0.3 * kn, 1e-12 * kt);

  const double mu = 0.4, dt = 1e-6;
  const double increment = kt * dt * v.norm();      // |dF_t| per step
  vt::Cell& cell = sim.cell;
  auto call = [&] {
    vt::compute_wall_forces(wc, sim.particles, cell, mu, dt);
    vt::sum_wall_forces(wc, cell);
  };

  call();
  const double un = wc.overlap[0];
  EXPECT_NEAR(un, u0, 1e-15);
  const double fn = wc.normal_force[0];
  EXPECT_DOUBLE_EQ(fn, kn * un);
  EXPECT_DOUBLE_EQ(cell.walls[4].normal_force, fn);
  EXPECT_DOUBLE_EQ(cell.walls[4].stiffness, kn);
  EXPECT_DOUBLE_EQ(cell.walls[4].damping, wc.normal_damping(0));
  const double limit = mu * std::abs(fn);
  // The limit is reached after limit / increment steps (about 55.6 here, not
  // an integer, so the last sticking step and the first capped one differ).
  const int stick_steps = static_cast<int>(std::floor(limit / increment));
  ASSERT_GT(stick_steps, 20);
  ASSERT_LT(stick_steps + 0.01, limit / increment);

  Vec3 ft_prev(0.0, 0.0, 0.0);
  for (int k = 1; k <= stick_steps + 30; ++k) {
    if (k > 1) call();
    const Vec3 ft(wc.ftx[0], wc.fty[0], wc.ftz[0]);
    const Vec3 total(wc.fx[0], wc.fy[0], wc.fz[0]);
    // The normal force does not change while the geometry is held.
    EXPECT_DOUBLE_EQ(wc.normal_force[0], fn);
    // Total force = F_n n + F_t with n = +z (into the cell).
    EXPECT_EQ(total.x(), ft.x());
    EXPECT_EQ(total.y(), ft.y());
    EXPECT_DOUBLE_EQ(total.z(), fn);
    EXPECT_EQ(ft.z(), 0.0);
    if (k <= stick_steps) {
      // Sticking: each step adds exactly -k_t v dt, and the force equals
      // -k_t times the accumulated tangential displacement k v dt.
      const Vec3 d_ft = ft - ft_prev;
      const Vec3 expected_increment = -kt * dt * v;
      EXPECT_NEAR(d_ft.x(), expected_increment.x(), 4 * kEps * ft.norm()) << "step " << k;
      EXPECT_NEAR(d_ft.y(), expected_increment.y(), 4 * kEps * ft.norm()) << "step " << k;
      const Vec3 expected = -kt * (k * dt * v);
      EXPECT_NEAR((ft - expected).norm(), 0.0, 1e-13 * expected.norm()) << "step " << k;
      EXPECT_LT(ft.norm(), limit);
    } else {
      // Sliding: on the Coulomb limit to rounding, opposite the sliding
      // velocity, and no longer growing.
      EXPECT_NEAR(ft.norm(), limit, 2 * kEps * limit) << "step " << k;
      EXPECT_NEAR(ft.normalized().dot(v.normalized()), -1.0, 4 * kEps) << "step " << k;
    }
    // Torque on the sphere from the branch vector -(r - u_n/2) n.
    const double l = kRadius - 0.5 * un;
    const Vec3 torque = (-l * Vec3::UnitZ()).cross(total);
    const vt::ParticleForces f = vt::sum_forces(sim.particles, sim.pairs, wc);
    EXPECT_NEAR((f.force(0) - total).norm(), 0.0, 1e-15 * total.norm());
    EXPECT_NEAR(f.tx[0], torque.x(), 1e-14 * l * total.norm());
    EXPECT_NEAR(f.ty[0], torque.y(), 1e-14 * l * total.norm());
    EXPECT_NEAR(f.tz[0], torque.z(), 1e-14 * l * total.norm());
    ft_prev = ft;
  }

  // Reversing the slip unloads the stored (capped, not the trial) force
  // elastically: one step back from the limit by exactly k_t v dt.
  const Vec3 on_limit = ft_prev;
  sim.particles.set_velocity(0, -v);
  call();
  const Vec3 unloaded(wc.ftx[0], wc.fty[0], wc.ftz[0]);
  EXPECT_NEAR((unloaded - (on_limit + kt * dt * v)).norm(), 0.0, 4 * kEps * limit);
  EXPECT_LT(unloaded.norm(), limit);

  // The contact opens: force and tangential state are dropped.
  sim.particles.set_position(0, Vec3(0.5, 0.5, kRadius + 1e-6));
  call();
  EXPECT_LT(wc.overlap[0], 0.0);
  EXPECT_EQ(wc.normal_force[0], 0.0);
  EXPECT_EQ(wc.ftx[0], 0.0);
  EXPECT_EQ(wc.fty[0], 0.0);
  EXPECT_EQ(wc.ftz[0], 0.0);
  EXPECT_EQ(wc.fx[0], 0.0);
  EXPECT_EQ(wc.fy[0], 0.0);
  EXPECT_EQ(wc.fz[0], 0.0);
  EXPECT_EQ(cell.walls[4].normal_force, 0.0);
  EXPECT_EQ(cell.walls[4].stiffness, 0.0);

  // A new contact starts from zero tangential force.
  sim.particles.set_position(0, pos);
  sim.particles.set_velocity(0, v);
  call();
  EXPECT_GT(wc.overlap[0], 0.0);
  const Vec3 fresh(wc.ftx[0], wc.fty[0], wc.ftz[0]);
  EXPECT_NEAR((fresh - (-kt * dt * v)).norm(), 0.0, 4 * kEps * increment);
}

TEST(ContactLaw, WallDashpotUsesTheRelativeNormalVelocity) {
  // The servo's walls move: the dashpot must see the sphere's velocity
  // relative to the wall, v_n = (v - v_wall) . n, positive when separating.
  // A wall receding from a resting sphere unloads it by c_n |v_wall|, one
  // advancing into it loads it by as much (what K_eff's C_w / dt term counts).
  for (const int w : {1, 4}) {            // x-high and z-low walls
    for (const double speed : {+0.01, -0.01}) {
      vt::Simulation sim = empty_simulation(1, 0.3, 1e-3);
      const double u0 = 1e-5;
      const int axis = vt::Cell::axis_of(w);
      const double inward = vt::Cell::inward_sign(w);
      Vec3 pos(0.5, 0.5, 0.5);
      pos[axis] = sim.cell.walls[w].position + inward * (kRadius - u0);
      sim.particles.set_sphere(0, pos, kRadius);
      rebuild(sim);
      vt::WallContacts& wc = sim.wall_contacts;
      ASSERT_EQ(wc.size(), 1u);
      ASSERT_EQ(wc.wall[0], w);
      // speed > 0: the wall moves outward (away from the sphere).
      sim.cell.walls[w].velocity = -inward * speed;
      vt::compute_wall_forces(wc, sim.particles, sim.cell, 0.0, 1e-6);
      vt::sum_wall_forces(wc, sim.cell);
      const double un = wc.overlap[0];
      EXPECT_NEAR(un, u0, 1e-15);
      const double expected = wc.normal_stiffness(0) * un - wc.normal_damping(0) * speed;
      EXPECT_NEAR(wc.normal_force[0], expected, 1e-12 * std::abs(expected))
          << "wall " << w << " speed " << speed;
      EXPECT_NEAR(sim.cell.walls[w].normal_force, expected, 1e-12 * std::abs(expected));
      EXPECT_EQ(sim.cell.walls[w].damping, wc.normal_damping(0));
      // The force on the sphere points into the cell, with no tangential part.
      const Vec3 f(wc.fx[0], wc.fy[0], wc.fz[0]);
      EXPECT_NEAR(f[axis], inward * expected, 1e-12 * std::abs(expected));
      EXPECT_EQ(f.norm(), std::abs(f[axis]));
    }
  }
}

TEST(ContactLaw, YadeDashpotActsOnTheIncidentVelocity) {
  // particles.dashpot = "yade": F_n = k_n u_n - c_n v_n (R_a + R_b) / (R_a +
  // R_b - u_n), Yade's ScGeom::getIncidentVel with avoidGranularRatcheting
  // (2r / (2r - u_n) at a wall); "linear" keeps c_n v_n. A large overlap
  // (a tenth of a radius) makes the factor 1.05 / 1.0526.
  for (const bool yade : {false, true}) {
    vt::Simulation sim = empty_simulation(2, 0.3, 1e-3);
    sim.material.yade_dashpot = yade;
    const double ra = 0.01, rb = 0.012, un = 1e-3, approach = 0.2;
    const Vec3 n = Vec3(2.0, 1.0, 2.0) / 3.0;
    sim.particles.set_sphere(0, Vec3(0.5, 0.5, 0.5), ra);
    sim.particles.set_sphere(1, Vec3(0.5, 0.5, 0.5) + (ra + rb - un) * n, rb);
    sim.particles.set_velocity(1, -approach * n);
    // ... and sphere 0 pressed into the x-low wall at the same speed.
    rebuild(sim);
    vt::PairContacts& pc = sim.pairs;
    ASSERT_EQ(pc.size(), 1u);
    ASSERT_EQ(pc.law.yade_dashpot, yade);
    vt::compute_pair_forces(pc, sim.particles, 0.0, 1e-6);
    const double factor = yade ? (ra + rb) / (ra + rb - un) : 1.0;
    const double fn = pc.normal_stiffness(0) * pc.overlap[0] + pc.normal_damping(0) * approach * factor;
    const Vec3 f(pc.fx[0], pc.fy[0], pc.fz[0]);
    EXPECT_NEAR(f.dot(n), fn, 1e-12 * fn) << (yade ? "yade" : "linear");

    vt::Simulation one = empty_simulation(1, 0.3, 1e-3);
    one.material.yade_dashpot = yade;
    one.particles.set_sphere(0, Vec3(ra - un, 0.5, 0.5), ra);
    one.particles.set_velocity(0, Vec3(-approach, 0.0, 0.0));
    rebuild(one);
    vt::WallContacts& wc = one.wall_contacts;
    ASSERT_EQ(wc.size(), 1u);
    vt::compute_wall_forces(wc, one.particles, one.cell, 0.0, 1e-6);
    const double wall_factor = yade ? 2.0 * ra / (2.0 * ra - un) : 1.0;
    const double wall_fn = wc.normal_stiffness(0) * wc.overlap[0] + wc.normal_damping(0) * approach * wall_factor;
    EXPECT_NEAR(wc.normal_force[0], wall_fn, 1e-12 * wall_fn) << (yade ? "yade" : "linear");
  }
}

// ---------------------------------------------------------------------------
// Tangential law between two spheres, with spins and torques.
// ---------------------------------------------------------------------------

struct PairSetup {
  vt::Simulation sim;
  Vec3 n;        // unit normal a -> b
  double ra, rb, un;
};

// Spheres 0 (radius ra) and 1 (radius rb) overlapping by un along n.
PairSetup make_pair(double ra, double rb, double un, const Vec3& n) {
  PairSetup s{empty_simulation(2, 0.3, 1e-3), n.normalized(), ra, rb, un};
  const Vec3 xa(0.5, 0.5, 0.5);
  s.sim.particles.set_sphere(0, xa, ra);
  s.sim.particles.set_sphere(1, xa + (ra + rb - un) * s.n, rb);
  rebuild(s.sim);
  return s;
}

TEST(ContactLaw, SphereSphereSticksThenSlidesWithConsistentTorques) {
  PairSetup s = make_pair(kRadius, 1.2 * kRadius, 8e-6, Vec3(2.0, -1.0, 2.0));
  vt::Simulation& sim = s.sim;
  vt::Particles& p = sim.particles;
  vt::PairContacts& pc = sim.pairs;
  ASSERT_EQ(pc.size(), 1u);
  ASSERT_EQ(sim.wall_contacts.size(), 0u);
  const Vec3 n = s.n;
  // Two unit vectors spanning the contact plane.
  const Vec3 t1 = n.unitOrthogonal(), t2 = n.cross(t1);
  // Translational and rotational velocities, the spins perpendicular to n (so
  // the stored force is not turned and the increments stay exact), plus a
  // normal approach that loads the dashpot.
  p.set_velocity(0, 0.03 * t1 - 0.02 * t2 + 0.004 * n);
  p.set_velocity(1, -0.01 * t1 + 0.05 * t2 - 0.001 * n);
  p.set_spin(0, 3.0 * t1 + 1.0 * t2);
  p.set_spin(1, -2.0 * t2 + 4.0 * t1);
  const double la = s.ra - 0.5 * s.un, lb = s.rb - 0.5 * s.un;
  const Vec3 xa = p.position(0), xb = p.position(1), xc = xa + la * n;
  // Relative velocity of b's material point at the contact with respect to
  // a's, computed independently from rigid-body kinematics.
  const Vec3 vrel = (p.velocity(1) + p.spin(1).cross(xc - xb)) -
                    (p.velocity(0) + p.spin(0).cross(xc - xa));
  const double vn = vrel.dot(n);
  const Vec3 vt_rel = vrel - vn * n;
  const double kn = pc.normal_stiffness(0), kt = pc.tangential_stiffness_now(0), cn = pc.normal_damping(0);
  // The overlap as the stored positions give it (the prescribed 8e-6 m less
  // the rounding of 0.5 m coordinates, ~1e-11 relative).
  const double un = s.ra + s.rb - (xb - xa).norm();
  EXPECT_NEAR(un, s.un, 1e-15);
  const double fn_expected = kn * un - cn * vn;
  ASSERT_GT(fn_expected, 0.0);

  const double mu = 0.3, dt = 2e-6;
  const double limit = mu * fn_expected;
  const int stick_steps = static_cast<int>(std::floor(limit / (kt * dt * vt_rel.norm())));
  ASSERT_GT(stick_steps, 20);
  vt::WallContacts& wc = sim.wall_contacts;
  for (int k = 1; k <= stick_steps + 20; ++k) {
    vt::compute_pair_forces(pc, p, mu, dt);
    EXPECT_NEAR(pc.overlap[0], s.un, 1e-15);
    const Vec3 fb(pc.fx[0], pc.fy[0], pc.fz[0]);
    EXPECT_NEAR(fb.dot(n), fn_expected, 1e-12 * fn_expected);
    EXPECT_NEAR(pc.normal_force_magnitude(0), fn_expected, 1e-12 * fn_expected);
    const Vec3 ft(pc.ftx[0], pc.fty[0], pc.ftz[0]);
    EXPECT_NEAR(ft.dot(n), 0.0, 1e-14 * limit);
    if (k <= stick_steps) {
      const Vec3 expected = -kt * (k * dt * vt_rel);  // -k_t x tangential displacement
      EXPECT_NEAR((ft - expected).norm(), 0.0, 1e-12 * expected.norm()) << "step " << k;
    } else {
      EXPECT_NEAR(ft.norm(), limit, 1e-12 * limit) << "step " << k;
      EXPECT_NEAR(ft.normalized().dot(vt_rel.normalized()), -1.0, 1e-12) << "step " << k;
    }
    // Force on b; on a it is minus this, at the same contact point.
    EXPECT_NEAR((fb - (fn_expected * n + ft)).norm(), 0.0, 1e-12 * fb.norm());
    const Vec3 fa = -fb;
    // The per-particle sums: the forces, and the torques from the branch
    // vectors (R - u_n/2) n: +la n from a, -lb n from b.
    const vt::ParticleForces f = vt::sum_forces(p, pc, wc);
    EXPECT_NEAR((f.force(0) - fa).norm(), 0.0, 1e-15 * fb.norm());
    EXPECT_NEAR((f.force(1) - fb).norm(), 0.0, 1e-15 * fb.norm());
    const Vec3 ta = f.torque(0), tb = f.torque(1);
    const double tol = 1e-13 * s.rb * fb.norm();
    EXPECT_NEAR((ta - (la * n).cross(fa)).norm(), 0.0, tol) << "step " << k;
    EXPECT_NEAR((tb - (-lb * n).cross(fb)).norm(), 0.0, tol) << "step " << k;
    // Angular momentum of the pair about the contact point is conserved by
    // the contact: both forces act at x_c, so the spins' torques must cancel
    // the moments of the forces about x_c taken at the centres. (Equivalently
    // la + lb = |x_b - x_a|: the two branch vectors end at the same point.)
    const Vec3 balance = ta + tb + (xa - xc).cross(fa) + (xb - xc).cross(fb);
    EXPECT_NEAR(balance.norm(), 0.0, tol) << "step " << k;
  }

  // Separating the spheres drops the tangential state of the pair.
  p.set_position(1, xa + (s.ra + s.rb + 1e-5) * n);
  vt::compute_pair_forces(pc, p, mu, dt);
  EXPECT_LT(pc.overlap[0], 0.0);
  EXPECT_EQ(pc.fx[0], 0.0);
  EXPECT_EQ(pc.fy[0], 0.0);
  EXPECT_EQ(pc.fz[0], 0.0);
  EXPECT_EQ(pc.ftx[0], 0.0);
  EXPECT_EQ(pc.fty[0], 0.0);
  EXPECT_EQ(pc.ftz[0], 0.0);
  EXPECT_EQ(pc.mx[0], 0.0);
  EXPECT_EQ(pc.my[0], 0.0);
  EXPECT_EQ(pc.mz[0], 0.0);
}

// ---------------------------------------------------------------------------
// The stored tangential force follows the contact plane.
// ---------------------------------------------------------------------------

// Signed angle from u to w about axis n (u, w in the plane normal to n).
double angle_about(const Vec3& u, const Vec3& w, const Vec3& n) {
  return std::atan2(u.cross(w).dot(n), u.dot(w));
}

TEST(ContactLaw, StoredTangentialForceTurnsWithTheMeanSpinAboutTheNormal) {
  PairSetup s = make_pair(kRadius, kRadius, 1e-5, Vec3(1.0, -3.0, 2.0));
  vt::Particles& p = s.sim.particles;
  vt::PairContacts& pc = s.sim.pairs;
  ASSERT_EQ(pc.size(), 1u);
  const Vec3 n = s.n;
  const double fn = pc.normal_stiffness(0) * s.un;
  const Vec3 ft0 = 0.1 * fn * n.unitOrthogonal();   // well inside the Coulomb cone
  const double mu = 0.5, dt = 1e-5, w = 100.0;      // w dt = 1e-3 rad per step

  // Spins about n give no slip at the contact point (w x n = 0), so the
  // only change of F_t is the rotation by the pair's mean spin.
  auto turned_by = [&](double wa, double wb) {
    pc.ftx[0] = ft0.x();
    pc.fty[0] = ft0.y();
    pc.ftz[0] = ft0.z();
    p.set_spin(0, wa * n);
    p.set_spin(1, wb * n);
    vt::compute_pair_forces(pc, p, mu, dt);
    const Vec3 ft(pc.ftx[0], pc.fty[0], pc.ftz[0]);
    EXPECT_NEAR(ft.dot(n), 0.0, 1e-15 * ft0.norm());
    // First-order rotation: the length grows by sqrt(1 + (w dt)^2) only.
    EXPECT_NEAR(ft.norm() / ft0.norm(), 1.0, 1e-6);
    return angle_about(ft0, ft, n);
  };
  // Both spinning with w: turned by w dt (atan(w dt) = w dt (1 - 3e-7)).
  const double both = turned_by(w, w);
  EXPECT_NEAR(both, w * dt, 1e-5 * w * dt);
  // Opposite sense: turned the other way.
  EXPECT_NEAR(turned_by(-w, -w), -w * dt, 1e-5 * w * dt);
  // Only one spinning: the mean spin w / 2 turns it by half as much.
  EXPECT_NEAR(turned_by(w, 0.0), 0.5 * w * dt, 1e-5 * w * dt);
  EXPECT_NEAR(turned_by(0.0, w), 0.5 * w * dt, 1e-5 * w * dt);
  // Counter-rotating (pure twist): the mean spin is zero, no turn.
  EXPECT_NEAR(turned_by(w, -w), 0.0, 1e-15);
  std::printf("[ measured ] F_t turned by %.9e rad for w dt = %.9e rad\n", both, w * dt);
}

TEST(ContactLaw, StoredTangentialForceIsProjectedOntoTheNewContactPlane) {
  PairSetup s = make_pair(kRadius, kRadius, 1e-5, Vec3(1.0, 1.0, 1.0));
  vt::Particles& p = s.sim.particles;
  vt::PairContacts& pc = s.sim.pairs;
  ASSERT_EQ(pc.size(), 1u);
  const Vec3 n0 = s.n;
  const double fn = pc.normal_stiffness(0) * s.un;
  const Vec3 ft0 = 0.2 * fn * n0.unitOrthogonal();
  pc.ftx[0] = ft0.x();
  pc.fty[0] = ft0.y();
  pc.ftz[0] = ft0.z();
  // Roll b around a by 0.02 rad about an axis in the old contact plane that
  // is not perpendicular to F_t, at the same centre distance: the new normal
  // has a component along the stored force.
  const Vec3 axis = (n0.cross(ft0).normalized() + ft0.normalized()).normalized();
  const Eigen::AngleAxisd roll(0.02, axis);
  const Vec3 n1 = roll * n0;
  p.set_position(1, p.position(0) + (2.0 * kRadius - s.un) * n1);
  // No motion at all: the only change is the projection.
  vt::compute_pair_forces(pc, p, 0.5, 1e-6);
  EXPECT_NEAR(pc.overlap[0], s.un, 1e-15);
  const Vec3 ft(pc.ftx[0], pc.fty[0], pc.ftz[0]);
  // The normal as the stored (rounded) positions give it.
  const Vec3 n_now = (p.position(1) - p.position(0)).normalized();
  EXPECT_NEAR((n_now - n1).norm(), 0.0, 1e-13);
  const Vec3 projected = ft0 - ft0.dot(n_now) * n_now;
  ASSERT_GT(std::abs(ft0.dot(n_now)), 1e-3 * ft0.norm());   // the projection does something
  EXPECT_NEAR((ft - projected).norm(), 0.0, 1e-14 * ft0.norm());
  EXPECT_NEAR(ft.dot(n_now), 0.0, 4 * kEps * ft0.norm());
}

// configs/small.toml mid-shear: friction on, sticking and sliding contacts,
// open slots, walls.
vt::Simulation sheared_small_sample() {
  const vt::Config config = vt::load_config(std::string(VT_SOURCE_DIR) + "/configs/small.toml");
  vt::Simulation sim = vt::build_simulation(config);
  vt::Protocol protocol(config, sim);
  while (sim.step < 12000) protocol.advance();
  return sim;
}

// The same slots with their shared constants stored in every slot instead.
template <class Slots>
Slots with_per_slot_constants(const Slots& shared) {
  Slots per_slot = shared;
  per_slot.alike.reset();
  per_slot.resize(per_slot.size());
  std::fill(per_slot.kn.begin(), per_slot.kn.end(), shared.alike->kn);
  std::fill(per_slot.cn.begin(), per_slot.cn.end(), shared.alike->cn);
  return per_slot;
}

}  // namespace

// The kernels' two paths: alike spheres read one radius and one set of
// constants as scalars, and must give the very bits that the same constants
// stored per slot give. On a sheared sample (sticking and sliding contacts,
// open slots, walls), for one kernel call from the same state.
TEST(ContactLaw, SharedConstantsGiveTheSameBitsAsPerSlotConstants) {
  const vt_test::OneThread one_thread;
  vt::Simulation sim = sheared_small_sample();
  ASSERT_TRUE(sim.pairs.alike.has_value());
  ASSERT_TRUE(sim.wall_contacts.alike.has_value());
  EXPECT_TRUE(sim.pairs.kn.empty());

  vt::PairContacts per_slot = with_per_slot_constants(sim.pairs);
  vt::WallContacts walls_per_slot = with_per_slot_constants(sim.wall_contacts);

  vt::compute_pair_forces(sim.pairs, sim.particles, sim.friction, sim.dt);
  vt::compute_pair_forces(per_slot, sim.particles, sim.friction, sim.dt);
  vt::compute_wall_forces(sim.wall_contacts, sim.particles, sim.cell, sim.wall_friction, sim.dt);
  vt::compute_wall_forces(walls_per_slot, sim.particles, sim.cell, sim.wall_friction, sim.dt);
  // Non-empty: a kernel that wrote nothing would compare equal too.
  auto same = [](const auto& a, const auto& b) { return !a.empty() && vt_test::same_bits(a, b); };
  std::size_t touching = 0, sliding = 0;
  for (std::size_t c = 0; c < sim.pairs.size(); ++c) {
    touching += sim.pairs.overlap[c] > 0.0;
    const double ft = std::hypot(sim.pairs.ftx[c], sim.pairs.fty[c], sim.pairs.ftz[c]);
    sliding += sim.pairs.overlap[c] > 0.0 &&
               ft >= (1.0 - 1e-12) * sim.friction * sim.pairs.normal_force_magnitude(c);
  }
  EXPECT_GT(touching, 100u);
  EXPECT_GT(sliding, 0u) << "no contact at the Coulomb limit: the cap was not exercised";
  EXPECT_LT(touching, sim.pairs.size()) << "no open slot";
  for (auto m : {&vt::PairContacts::ftx, &vt::PairContacts::fty, &vt::PairContacts::ftz,
                 &vt::PairContacts::overlap, &vt::PairContacts::fx, &vt::PairContacts::fy,
                 &vt::PairContacts::fz, &vt::PairContacts::mx, &vt::PairContacts::my,
                 &vt::PairContacts::mz})
    EXPECT_TRUE(same(sim.pairs.*m, per_slot.*m));
  for (auto m : {&vt::WallContacts::ftx, &vt::WallContacts::fty, &vt::WallContacts::ftz,
                 &vt::WallContacts::overlap, &vt::WallContacts::normal_force,
                 &vt::WallContacts::fx, &vt::WallContacts::fy, &vt::WallContacts::fz,
                 &vt::WallContacts::mx, &vt::WallContacts::my, &vt::WallContacts::mz})
    EXPECT_TRUE(same(sim.wall_contacts.*m, walls_per_slot.*m));
}

// The pair loop's two builds (contact_kernel.hpp, PairLoads): scalar loads
// and hardware gathers, the latter with and without prefetching, read the
// same values and do the same arithmetic, so every result, the carried
// state and the dissipation sums must have the same bits, in each of the
// loop's variants (shared or per-slot constants, plain, Yade's dashpot or
// its shear geometry), and for any thread count. On a sheared sample, from
// the same state.
TEST(ContactLaw, BothBuildsOfThePairLoopGiveTheSameBits) {
  const vt_test::OneThread one_thread;
  vt::Simulation sim = sheared_small_sample();
  ASSERT_TRUE(sim.pairs.alike.has_value());
  ASSERT_LT(sim.pairs.size(), vt::kGatherSlots) << "the step itself would take the gathers";

  vt::PairContacts per_slot = with_per_slot_constants(sim.pairs);
  const auto same_bits = [](const auto& a, const auto& b) {
    return !a.empty() && vt_test::same_bits(a, b);
  };
  for (const vt::PairLoads loads : {vt::PairLoads::gathers, vt::PairLoads::gathers_prefetching})
    for (const int yade : {0, 1, 2})  // plain, Yade's dashpot, and its shear geometry too
      for (const vt::PairContacts* start : {&sim.pairs, &per_slot}) {
        SCOPED_TRACE(std::string(start->alike ? "shared" : "per-slot") + " constants, " +
                     (yade == 0 ? "plain" : yade == 1 ? "Yade's dashpot" : "Yade's ScGeom") + ", " +
                     (loads == vt::PairLoads::gathers ? "gathers" : "gathers and prefetch"));
        vt::PairContacts scalar = *start, gathers = *start;
        scalar.law.yade_dashpot = gathers.law.yade_dashpot = yade > 0;
        scalar.law.yade_shear = gathers.law.yade_shear = yade == 2;
        scalar.resize(scalar.size());  // the last normals (zero: every slot new)
        gathers.resize(gathers.size());
        vt::StepDissipation scalar_sums, gather_sums;
        scalar_sums.fit(0, scalar.size(), 0);
        gather_sums.fit(0, gathers.size(), 0);
        // Two calls: the second reads the state and dashpot forces the first
        // wrote. The gathers' work-shared by 3 threads, as a step shares it.
        for (int call = 0; call < 2; ++call) {
          vt::compute_pair_forces(scalar, sim.particles, sim.friction, sim.dt, scalar_sums,
                                  vt::PairLoads::scalar);
#pragma omp parallel num_threads(3)
          vt::compute_pair_forces(gathers, sim.particles, sim.friction, sim.dt, gather_sums,
                                  loads);
        }
        for (auto m : {&vt::PairContacts::ftx, &vt::PairContacts::fty, &vt::PairContacts::ftz,
                       &vt::PairContacts::overlap, &vt::PairContacts::fx, &vt::PairContacts::fy,
                       &vt::PairContacts::fz, &vt::PairContacts::mx, &vt::PairContacts::my,
                       &vt::PairContacts::mz})
          EXPECT_TRUE(same_bits(scalar.*m, gathers.*m));
        EXPECT_TRUE(same_bits(scalar.dashpot, gathers.dashpot));
        if (yade == 2) EXPECT_TRUE(same_bits(scalar.noz, gathers.noz));
        EXPECT_TRUE(same_bits(scalar_sums.pair_viscous, gather_sums.pair_viscous));
        EXPECT_TRUE(same_bits(scalar_sums.pair_friction, gather_sums.pair_friction));
        // Not vacuous: the second call had dissipation to count.
        EXPECT_GT(scalar_sums.pair_viscous[0] + scalar_sums.pair_friction[0], 0.0);
      }
}
