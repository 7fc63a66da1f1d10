// particles.shear_geometry = "yade" (docs/model.md section 2.1): Yade's
// ScGeom for the tangential spring, against its formulas and against the
// reason Yade has it. The increment takes alpha (R_a + R_b) / (R_a + R_b -
// u_n) on the translational part and the spins at the full radii
// (getIncidentVel with avoidGranularRatcheting); the stored force turns
// about n_old x n and the old normal and is never projected (rotate); and
// McNamara's cycle (approach, roll, withdraw, roll back) leaves no force
// behind, where the contact point's shrinking lever leaves one.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>

#include <Eigen/Geometry>

#include "contact_setup.hpp"
#include "engine/contact_kernel.hpp"
#include "engine/simulation.hpp"

namespace {

using vt::Vec3;
using vt_test::empty_simulation;
using vt_test::kRadius;
using vt_test::rebuild;

// Spheres 0 (radius ra) and 1 (radius rb) overlapping by un along n, with
// the contact-point law or Yade's (both its dashpot and its geometry).
vt::Simulation overlapping_pair(double ra, double rb, double un, const Vec3& n, bool yade,
                                double damping_ratio = 0.0) {
  vt::Simulation sim = empty_simulation(2, damping_ratio, 1e-3);
  sim.material.yade_dashpot = sim.material.yade_shear = yade;
  const Vec3 xa(0.5, 0.5, 0.5);
  sim.particles.set_sphere(0, xa, ra);
  sim.particles.set_sphere(1, xa + (ra + rb - un) * n, rb);
  rebuild(sim);
  return sim;
}

Vec3 stored_force(const vt::PairContacts& pc) { return {pc.ftx[0], pc.fty[0], pc.ftz[0]}; }

void store_force(vt::PairContacts& pc, const Vec3& f) {
  pc.ftx[0] = f.x();
  pc.fty[0] = f.y();
  pc.ftz[0] = f.z();
}

}  // namespace

TEST(YadeShearGeometry, IncrementTakesAlphaOnTranslationAndTheFullRadiiForSpins) {
  const double ra = 0.01, rb = 0.012, un = 1e-3, dt = 1e-6, mu = 10.0;  // alpha = 1.048
  const Vec3 n = Vec3(2.0, 1.0, 2.0) / 3.0;
  const Vec3 va(0.3, -0.1, 0.2), vb(-0.2, 0.4, 0.1), wa(5.0, -3.0, 2.0), wb(-4.0, 6.0, 1.0);
  Vec3 increment[2];
  for (const bool yade : {false, true}) {
    SCOPED_TRACE(yade ? "yade" : "contact_point");
    vt::Simulation sim = overlapping_pair(ra, rb, un, n, yade, 0.3);
    vt::PairContacts& pc = sim.pairs;
    ASSERT_EQ(pc.size(), 1u);
    ASSERT_EQ(pc.nox.size(), yade ? 1u : 0u);
    sim.particles.set_velocity(0, va);
    sim.particles.set_velocity(1, vb);
    sim.particles.set_spin(0, wa);
    sim.particles.set_spin(1, wb);
    vt::compute_pair_forces(pc, sim.particles, mu, dt);
    const double u = pc.overlap[0];
    ASSERT_NEAR(u, un, 1e-15);
    const double alpha = (ra + rb) / (ra + rb - u), la = ra - 0.5 * u, lb = rb - 0.5 * u;
    const Vec3 vr = yade ? Vec3(alpha * (vb - va) + wb.cross(-rb * n) - wa.cross(ra * n))
                         : Vec3((vb + wb.cross(-lb * n)) - (va + wa.cross(la * n)));
    const Vec3 vt = vr - vr.dot(n) * n;
    const double kt = pc.tangential_stiffness_now(0);
    const Vec3 expected = -kt * dt * vt;  // a new contact: nothing stored to turn
    increment[yade] = stored_force(pc);
    EXPECT_LT((increment[yade] - expected).norm(), 1e-12 * expected.norm());
    // The dashpot on the same incident velocity: on alpha v_n for Yade's.
    const double vn = (vb - va).dot(n) * (yade ? alpha : 1.0);
    const double fn = pc.normal_stiffness(0) * u - pc.normal_damping(0) * vn;
    EXPECT_NEAR(Vec3(pc.fx[0], pc.fy[0], pc.fz[0]).dot(n), fn, 1e-12 * std::abs(fn));
  }
  // Not vacuous: the two geometries give increments 5 % apart here.
  EXPECT_GT((increment[1] - increment[0]).norm(), 0.01 * increment[0].norm());
}

TEST(YadeShearGeometry, StoredForceTurnsAboutTheOldNormalAndIsNotProjected) {
  const double un = 1e-5, dt = 1e-5, w = 100.0;
  const Vec3 n0 = Vec3(1.0, 1.0, 1.0).normalized();
  vt::Simulation sim = overlapping_pair(kRadius, kRadius, un, n0, true);
  vt::Particles& p = sim.particles;
  vt::PairContacts& pc = sim.pairs;
  ASSERT_EQ(pc.size(), 1u);
  vt::compute_pair_forces(pc, p, 0.5, dt);  // at rest: keeps n0, stores no force
  ASSERT_EQ(stored_force(pc).norm(), 0.0);
  const Vec3 n_old(pc.nox[0], pc.noy[0], pc.noz[0]);
  EXPECT_LT((n_old - n0).norm(), 1e-15);
  const Vec3 ft0 = 0.2 * pc.normal_stiffness(0) * un * n0.unitOrthogonal();
  // Roll b around a by 0.02 rad about an axis in the old plane, and spin
  // both spheres about the old normal by w dt over the step.
  const Vec3 axis = (n0.cross(ft0).normalized() + ft0.normalized()).normalized();
  const Vec3 n1 = Eigen::AngleAxisd(0.02, axis) * n0;
  p.set_position(1, p.position(0) + (2.0 * kRadius - un) * n1);
  p.set_spin(0, w * n0);
  p.set_spin(1, w * n0);
  store_force(pc, ft0);
  vt::compute_pair_forces(pc, p, 0.5, dt);
  const Vec3 n = (p.position(1) - p.position(0)).normalized();
  // ScGeom::rotate, then the increment of the spins at the full radii.
  const Vec3 tilted = ft0 - ft0.cross(n_old.cross(n));
  const Vec3 turned = tilted - tilted.cross(0.5 * dt * n_old.dot(2.0 * w * n0) * n_old);
  const Vec3 vr = (w * n0).cross(-kRadius * n) - (w * n0).cross(kRadius * n);
  const Vec3 expected = turned - pc.tangential_stiffness_now(0) * dt * (vr - vr.dot(n) * n);
  const Vec3 ft = stored_force(pc);
  EXPECT_LT((ft - expected).norm(), 1e-13 * ft0.norm());
  // Unprojected: the first-order turn leaves a part along the new normal of
  // third order in the tilt (theta^3 / 2 of |F| at most, 4e-6 here, and the
  // twist's), where the contact-point law leaves none but rounding.
  const double along = std::abs(ft.dot(n)) / ft0.norm();
  std::printf("[ measured ] F . n_new / |F| = %.3e after a 0.02 rad tilt\n", along);
  EXPECT_GT(along, 1e-6);
  EXPECT_LT(along, 1e-4);
  // The new normal is kept for the next step.
  EXPECT_LT((Vec3(pc.nox[0], pc.noy[0], pc.noz[0]) - n).norm(), 1e-15);
}

// McNamara's cycle at a sticking contact, sphere a held: b approaches by
// du, rolls by an angle, withdraws by du and rolls back. Every motion is
// undone, so an elastic contact must end with the force it started with
// (none). Yade's full-radius lever gives that to rounding; the contact
// point's lever R - u/2 is shorter while rolling at the larger overlap, and
// the cycle ratchets k_t (du / 2) times the angle.
TEST(YadeShearGeometry, McNamaraCycleLeavesNoForceWhereTheContactPointLeverRatchets) {
  const double un = 1e-4, du = 1e-4, dt = 1e-6, speed = 1.0, spin = 10.0, mu = 10.0;
  const int steps = 100;  // each leg: du = speed * steps * dt
  double residual[2] = {}, peak[2] = {}, ratchet = 0.0;
  for (const bool yade : {false, true}) {
    vt::Simulation sim = overlapping_pair(kRadius, kRadius, un, Vec3(1.0, 0.0, 0.0), yade);
    vt::Particles& p = sim.particles;
    vt::PairContacts& pc = sim.pairs;
    ASSERT_EQ(pc.size(), 1u);
    double lever_rolling[2] = {};
    const auto leg = [&](const Vec3& v, const Vec3& w, int index) {
      p.set_velocity(1, v);
      p.set_spin(1, w);
      for (int k = 0; k < steps; ++k) {
        vt::compute_pair_forces(pc, p, mu, dt);
        p.set_position(1, p.position(1) + v * dt);
        peak[yade] = std::max(peak[yade], stored_force(pc).norm());
        if (index >= 0) lever_rolling[index] = kRadius - 0.5 * pc.overlap[0];
      }
    };
    leg(Vec3(-speed, 0.0, 0.0), Vec3::Zero(), -1);
    leg(Vec3::Zero(), Vec3(0.0, 0.0, spin), 0);
    leg(Vec3(speed, 0.0, 0.0), Vec3::Zero(), -1);
    leg(Vec3::Zero(), Vec3(0.0, 0.0, -spin), 1);
    residual[yade] = stored_force(pc).norm();
    if (!yade)
      ratchet = pc.tangential_stiffness_now(0) * spin * steps * dt *
                (lever_rolling[1] - lever_rolling[0]);
  }
  std::printf("[ measured ] F_t after the cycle: contact point %.6e N (k_t du/2 angle = %.6e), "
              "Yade %.3e N, of a peak %.4g N\n",
              residual[0], ratchet, residual[1], peak[1]);
  EXPECT_NEAR(ratchet, peak[0] * du / (2.0 * kRadius), 0.05 * ratchet);
  EXPECT_NEAR(residual[0], ratchet, 1e-6 * ratchet);
  EXPECT_LT(residual[1], 1e-12 * peak[1]);
}
