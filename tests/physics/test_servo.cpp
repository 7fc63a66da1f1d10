// The stress servo of the walls (docs/model.md section 4) against a
// synthetic spring-dashpot specimen: counting the dashpots converges where
// Yade's rule chatters, the velocity limit holds on the filtered motion, and
// Yade's variant (the limit before the filter) behaves as Yade's does; and,
// in the engine, the stiffness refreshed at Yade's interval.
#include <gtest/gtest.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdio>
#include <numbers>
#include <string>

#include "config/config.hpp"
#include "engine/contact_law.hpp"
#include "engine/servo.hpp"
#include "engine/walls.hpp"
#include "one_thread.hpp"
#include "protocol/protocol.hpp"
#include "setup/specimen.hpp"

namespace {

constexpr double kDt = 1.58e-5;  // s, the reference material's step at f = 0.5

// A wall (x-high, wall 1) pressed by a linear spring-dashpot "specimen" with the
// stiffness and damping of ~30 wall contacts of the reference material:
// F = K (x0 - x) - C v, v the wall's outward velocity (the contacts'
// separation rate). C / K = 3.9e-5 s, 2.5 dt.
struct SyntheticSpecimen {
  double K, C, x0;
  double force(const vt::Wall& w) const { return K * (x0 - w.position) - C * w.velocity; }
  void load(vt::Wall& w) const {
    w.normal_force = force(w);
    w.stiffness = K;
    w.damping = C;
  }
};

SyntheticSpecimen reference_specimen(int contacts) {
  const vt::Material m;
  const double r = 0.01, mass = 1000.0 * 4.0 / 3.0 * std::numbers::pi * r * r * r;
  const vt::ContactConstants k = vt::wall_constants(r, mass, m);
  return {contacts * k.normal_stiffness, contacts * k.normal_damping, 0.3};
}

constexpr double kTargetForce = 40e3 * 0.3 * 0.3;   // 40 kPa on a 0.3 m face, N

struct ServoRun {
  double max_error_tail;   // max |F - F_target| / F_target over the last `tail` steps
  double max_speed;        // max |wall velocity| over the run
  int saturated_tail;      // steps at the velocity limit among the last `tail`
  int reversals_tail;      // steps among the last `tail` whose motion reverses the previous one
  double mean_force_tail;  // mean F over the last `tail` steps, N
  int last_unsettled;      // last step with |F - F_target| / F_target >= 1e-3
};

ServoRun run_servo(const vt::ServoParams& params, int steps, int tail) {
  const SyntheticSpecimen s = reference_specimen(30);
  EXPECT_NEAR(s.C / s.K, 3.9e-5, 0.05e-5);
  vt::Wall wall;
  wall.mode = vt::WallMode::Stress;
  wall.position = s.x0;   // touching with zero force: the servo must push in
  ServoRun out{0.0, 0.0, 0, 0, 0.0, -1};
  for (int k = 0; k < steps; ++k) {
    s.load(wall);
    if (std::abs(wall.normal_force - kTargetForce) >= 1e-3 * kTargetForce) out.last_unsettled = k;
    if (k >= steps - tail) {
      out.max_error_tail =
          std::max(out.max_error_tail, std::abs(wall.normal_force - kTargetForce) / kTargetForce);
    }
    if (k >= steps - tail) out.mean_force_tail += wall.normal_force / tail;
    const double previous_velocity = wall.velocity;
    vt::servo_step(wall, 1, kTargetForce, params.max_velocity, params, kDt);
    if (k >= steps - tail && wall.velocity * previous_velocity < 0.0) ++out.reversals_tail;
    out.max_speed = std::max(out.max_speed, std::abs(wall.velocity));
    if (k >= steps - tail && std::abs(wall.velocity) >= params.max_velocity * (1 - 1e-9))
      ++out.saturated_tail;
  }
  return out;
}

TEST(Servo, CountingDashpotsConvergesOnThisMaterial) {
  // K_eff = K + C / dt: a move delta changes the spring force by K delta and
  // the dashpot force by C delta / dt, both counted, so the step is right.
  vt::ServoParams params;   // stress_damping 0.25, memory 0.8, v_max 1 m/s
  params.count_dashpots = true;
  const ServoRun run = run_servo(params, 2000, 500);
  std::printf("[ measured ] servo with dashpots: within 1e-3 from step %d on, max rel. error over "
              "the last 500 of 2000 steps %.3e, max speed %.3f m/s\n",
              run.last_unsettled + 1, run.max_error_tail, run.max_speed);
  EXPECT_LT(run.max_error_tail, 1e-3);
  // Within 1e-3 for good after ~16 steps (8 of them at the velocity limit,
  // closing the 1.2e-4 m gap to the equilibrium overlap).
  EXPECT_LT(run.last_unsettled, 50);
  EXPECT_LE(run.max_speed, params.max_velocity * (1 + 1e-12));
  EXPECT_EQ(run.saturated_tail, 0);
  EXPECT_EQ(run.reversals_tail, 0);            // settled, not chattering
}

TEST(Servo, YadeRuleWithoutDashpotsChattersOnThisMaterial) {
  // Yade's K_eff = K: the dashpots (C / K = 2.5 dt) turn each correction into
  // a force the next step over-corrects; the linearised loop is unstable and
  // the raw correction saturates at +-v_max dt with alternating sign, which
  // the filter turns into a period-2 chatter of +-0.75 / 1.8 v_max. This is
  // why the dashpot term exists: the same run as above does NOT converge.
  vt::ServoParams params;
  params.count_dashpots = false;
  const ServoRun run = run_servo(params, 2000, 500);
  std::printf("[ measured ] servo without dashpots (Yade): max rel. error over the last 500 steps "
              "%.3e, %d reversals, speed %.4f m/s, mean force %+.2f %% off target\n",
              run.max_error_tail, run.reversals_tail, run.max_speed,
              100.0 * (run.mean_force_tail / kTargetForce - 1.0));
  EXPECT_GT(run.max_error_tail, 1e-3);
  EXPECT_GT(run.max_error_tail, 0.05);        // not a slow approach: a +-16 % force swing
  EXPECT_GE(run.reversals_tail, 495);          // the wall reverses every step
  EXPECT_EQ(run.last_unsettled, 1999);         // never settles
  EXPECT_LE(run.max_speed, params.max_velocity * (1 + 1e-12));
}

TEST(Servo, FilteredMotionNeverExceedsTheVelocityLimit) {
  // A huge, persistent force error: the raw correction saturates at
  // v_max dt every step, and the filter T = 0.75 delta + 0.8 T_prev would
  // build it up to 3.75 v_max dt (Yade's behaviour). The limit applies to the
  // filtered motion, so the wall moves by at most v_max dt.
  vt::ServoParams params;
  params.max_velocity = 0.5;
  const double limit = params.max_velocity * kDt;
  for (const int w : {0, 1, 2, 3, 4, 5}) {
    for (const double sign : {+1.0, -1.0}) {
      vt::Wall wall;
      wall.mode = vt::WallMode::Stress;
      wall.position = 0.1;
      int at_limit = 0;
      for (int k = 0; k < 200; ++k) {
        wall.stiffness = 1e3;   // soft, so the raw correction is far beyond the limit
        wall.damping = 0.0;
        wall.normal_force = kTargetForce * (1.0 + sign);   // 2x target, or zero force
        const double before = wall.position;
        vt::servo_step(wall, w, kTargetForce, params.max_velocity, params, kDt);
        const double moved = wall.position - before;
        // The engine's filtered translation is capped exactly; the position
        // difference carries the rounding of a 0.1 m coordinate (~1e-12 limit).
        ASSERT_LE(std::abs(wall.translation), limit) << "wall " << w << " step " << k;
        ASSERT_LE(std::abs(moved), limit * (1 + 1e-9)) << "wall " << w << " step " << k;
        ASSERT_LE(std::abs(wall.velocity), params.max_velocity * (1 + 1e-12));
        // Too much force: outward (away from the cell); too little: inward.
        EXPECT_GT(moved * sign * -vt::Cell::inward_sign(w), 0.0);
        if (std::abs(std::abs(moved) - limit) <= 1e-9 * limit) ++at_limit;
      }
      EXPECT_GE(at_limit, 198) << "wall " << w;   // saturated after the filter's start-up
    }
  }
}

TEST(Servo, WallWithoutContactsAdvancesInwardAtTheLimit) {
  // No contacts (K_w = C_w = 0, no force): the wall closes in on the sample
  // at v_max. The filter starts at 0.75 v_max dt, then sits on the limit.
  vt::ServoParams params;
  const double limit = params.max_velocity * kDt;
  vt::Cell cell = vt::Cell::cube(0.3, vt::WallMode::Stress);
  for (int k = 0; k < 50; ++k) {
    for (int w = 0; w < 6; ++w) {
      vt::Wall& wall = cell.walls[w];
      wall.normal_force = wall.stiffness = wall.damping = 0.0;
      const double before = wall.position;
      vt::servo_step(wall, w, kTargetForce, params.max_velocity, params, kDt);
      const double inward = (wall.position - before) * vt::Cell::inward_sign(w);
      if (k == 0)
        EXPECT_NEAR(inward, (1.0 - params.stress_damping) * limit, 1e-9 * limit);
      else
        EXPECT_NEAR(inward, limit, 1e-9 * limit) << "wall " << w << " step " << k;
    }
  }
  // Every wall advanced by (49 + 0.75) v_max dt.
  for (int axis = 0; axis < 3; ++axis)
    EXPECT_NEAR(cell.length(axis), 0.3 - 2.0 * 49.75 * limit, 1e-12);
  // A wall with no contacts and no target (zero force wanted) stays put.
  vt::Wall idle;
  idle.position = 0.3;
  vt::servo_step(idle, 1, 0.0, params.max_velocity, params, kDt);
  EXPECT_EQ(idle.position, 0.3);
}

TEST(Servo, YadeLimitBeforeTheFilterBuildsUpTo375TimesTheLimit) {
  // servo.limit = "before_filter" (Yade's TriaxialStressController): the raw
  // correction is capped at v dt, the filter T = 0.75 delta + 0.8 T_prev is
  // not, so a persistent error drives T to 0.75 / 0.2 = 3.75 v dt; the wall
  // moves by its velocity T / dt times dt, as Yade's NewtonIntegrator does.
  vt::ServoParams params;
  params.limit_before_filter = true;
  params.count_dashpots = false;
  const double v = 0.5, limit = v * kDt;
  for (const int w : {0, 1, 2, 3, 4, 5}) {
    for (const double sign : {+1.0, -1.0}) {
      vt::Wall wall;
      wall.mode = vt::WallMode::Stress;
      wall.position = 0.1;
      double expected = 0.0;   // Yade's recursion, in Yade's order
      for (int k = 0; k < 300; ++k) {
        wall.stiffness = 1e3;
        wall.normal_force = kTargetForce * (1.0 + sign);
        const double before = wall.position;
        vt::servo_step(wall, w, kTargetForce, v, params, kDt);
        expected = (1.0 - 0.25) * (sign * limit) + 0.8 * expected;
        ASSERT_EQ(wall.translation, expected) << "wall " << w << " step " << k;
        const double outward = -vt::Cell::inward_sign(w);
        ASSERT_EQ(wall.velocity, outward * expected / kDt);
        ASSERT_EQ(wall.position, before + wall.velocity * kDt);
      }
      EXPECT_NEAR(std::abs(wall.translation), 3.75 * limit, 1e-12 * limit) << "wall " << w;
    }
  }
}

TEST(Servo, YadeWallWithoutContactsIsFilteredTowardsItsTarget) {
  // No contact (K = 0): Yade takes the raw correction as v dt towards the
  // target, and filters it like any other: 0.75, 1.35, 1.83 ... v, up to
  // 3.75 v (not v, as the after-filter rule keeps it).
  vt::ServoParams params;
  params.limit_before_filter = true;
  const double v = 1.0, limit = v * kDt;
  vt::Cell cell = vt::Cell::cube(0.3, vt::WallMode::Stress);
  double expected = 0.0;
  for (int k = 0; k < 60; ++k) {
    expected = 0.75 * limit + 0.8 * expected;
    for (int w = 0; w < 6; ++w) {
      vt::Wall& wall = cell.walls[w];
      wall.normal_force = wall.stiffness = wall.damping = 0.0;
      vt::servo_step(wall, w, kTargetForce, v, params, kDt);
      ASSERT_EQ(wall.translation, -expected) << "wall " << w << " step " << k;   // inward
      ASSERT_EQ(wall.velocity * vt::Cell::inward_sign(w), expected / kDt);
    }
  }
  EXPECT_GT(expected, 3.7 * limit);
  // No force wanted and none felt: Yade's t = 0, the wall coasts on its memory only.
  vt::Wall idle;
  idle.position = 0.3;
  vt::servo_step(idle, 1, 0.0, v, params, kDt);
  EXPECT_EQ(idle.position, 0.3);
  EXPECT_EQ(idle.translation, 0.0);
}

TEST(Servo, YadeAxisLimitIsTheAxisShareOfTheCell) {
  // 3 l_k / (l_x + l_y + l_z) v: exactly v in a cube, more on the long axis.
  vt::Cell cube = vt::Cell::cube(0.17, vt::WallMode::Stress);
  for (int axis = 0; axis < 3; ++axis) EXPECT_EQ(vt::yade_axis_limit(cube, axis, 0.7), 0.7);
  vt::Cell box = vt::Cell::cube(0.1, vt::WallMode::Stress);
  box.wall(5).position = 0.2;   // 0.1 x 0.1 x 0.2
  EXPECT_DOUBLE_EQ(vt::yade_axis_limit(box, 0, 1.0), 0.75);
  EXPECT_DOUBLE_EQ(vt::yade_axis_limit(box, 1, 1.0), 0.75);
  EXPECT_DOUBLE_EQ(vt::yade_axis_limit(box, 2, 1.0), 1.5);
}

}  // namespace

// servo.stiffness_interval = 10 (Yade's stiffnessUpdateInterval default):
// the wall stiffness and damping the servo divides by are the sums over the
// wall's touching contacts at every step of the first 100 and at every 10th
// step after, and held in between; the force is always this step's. The
// small experiment's compaction, stepped through the engine.
TEST(Servo, StiffnessIsRefreshedEveryIntervalAsYadeDoes) {
  const vt_test::OneThread one_thread;
  const vt::Config config = vt::load_config(std::string(VT_SOURCE_DIR) + "/configs/small.toml",
                                            {"servo.stiffness_interval = 10"});
  vt::Simulation sim = vt::build_simulation(config);
  vt::Protocol protocol(config, sim);
  int held = 0, stale = 0;
  std::array<double, 6> last_refresh{};
  while (sim.step < 3000) {
    const std::int64_t step = sim.step;  // Yade's O.iter while this step runs
    protocol.advance();
    for (int w = 0; w < 6; ++w) {
      double force = 0.0, stiffness = 0.0, damping = 0.0;
      const vt::WallContacts& wc = sim.wall_contacts;
      for (std::size_t c = 0; c < wc.size(); ++c)
        if (wc.wall[c] == w && wc.overlap[c] > 0.0) {
          force += wc.normal_force[c];
          stiffness += wc.normal_stiffness(c);
          damping += wc.normal_damping(c);
        }
      const vt::Wall& wall = sim.cell.wall(w);
      EXPECT_EQ(wall.normal_force, force);
      const bool refresh = step < 100 || step % 10 == 0;
      if (refresh) {
        ASSERT_EQ(wall.stiffness, stiffness) << "step " << step << " wall " << w;
        ASSERT_EQ(wall.damping, damping);
        last_refresh[static_cast<std::size_t>(w)] = stiffness;
      } else {
        ASSERT_EQ(wall.stiffness, last_refresh[static_cast<std::size_t>(w)]) << "step " << step;
        ++held;
        if (wall.stiffness != stiffness) ++stale;
      }
    }
  }
  // Not vacuous: the held value often differed from the current sum.
  EXPECT_GT(held, 10000);
  EXPECT_GT(stale, 100);
  std::printf("[ measured ] %d wall-steps held the last refresh, %d of them stale\n", held, stale);
}
