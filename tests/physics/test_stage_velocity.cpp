// Stage-wise servo velocity limits (compaction., shear., vibration.
// max_velocity; 0: servo.max_velocity), as Yade scripts change max_vel
// between stages, and the compaction's second cap: the small experiment
// stepped through the protocol, the fastest stress-controlled wall measured.
#include <gtest/gtest.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdio>
#include <string>
#include <vector>

#include "config/config.hpp"
#include "one_thread.hpp"
#include "protocol/protocol.hpp"
#include "setup/specimen.hpp"

namespace {

const std::string kSmall = std::string(VT_SOURCE_DIR) + "/configs/small.toml";

// The fastest stress-controlled wall in compaction, shear and vibration.
std::array<double, 3> fastest_servo_wall(const std::vector<std::string>& overrides) {
  const vt_test::OneThread one_thread;
  const vt::Config config = vt::load_config(kSmall, overrides);
  vt::Simulation sim = vt::build_simulation(config);
  vt::Protocol protocol(config, sim);
  std::array<double, 3> fastest{};
  while (!protocol.finished()) {
    // The stage of this step (a stage begins at the step after the last one's end).
    const bool next = protocol.state.next_stage_pending;
    const auto stage = static_cast<std::size_t>(protocol.state.stage) - 1 + (next ? 1 : 0);
    protocol.advance();
    for (int w = 0; w < 6; ++w)
      if (sim.cell.wall(w).mode == vt::WallMode::Stress)
        fastest.at(stage) = std::max(fastest.at(stage), std::abs(sim.cell.wall(w).velocity));
  }
  return fastest;
}

TEST(StageVelocity, EachStageKeepsItsOwnLimit) {
  const std::array<double, 3> plain = fastest_servo_wall({"vibration.duration = 0.04"});
  const std::array<double, 3> staged = fastest_servo_wall(
      {"vibration.duration = 0.04", "compaction.max_velocity = 0.4", "shear.max_velocity = 0.002",
       "vibration.max_velocity = 0.003"});
  std::printf("[ measured ] fastest servo wall per stage: servo.max_velocity 1 m/s: %.4g %.4g %.4g; "
              "staged 0.4 / 0.002 / 0.003: %.4g %.4g %.4g m/s\n",
              plain[0], plain[1], plain[2], staged[0], staged[1], staged[2]);
  // Compaction starts with walls touching nothing: they close in at the limit.
  EXPECT_DOUBLE_EQ(plain[0], 1.0);
  EXPECT_LE(staged[0], 0.4 * (1 + 1e-12));
  EXPECT_GT(staged[0], 0.4 * (1 - 1e-9));
  // The lateral walls of shear and vibration move faster than these limits
  // under servo.max_velocity alone, and are held to them when set.
  ASSERT_GT(plain[1], 0.002);
  ASSERT_GT(plain[2], 0.003);
  EXPECT_LE(staged[1], 0.002 * (1 + 1e-12));
  EXPECT_LE(staged[2], 0.003 * (1 + 1e-12));
}

TEST(StageVelocity, UnsetStageLimitsAreTheServoLimitBitForBit) {
  // Setting each stage's limit to servo.max_velocity changes nothing.
  const vt_test::OneThread one_thread;
  auto finish = [](const std::vector<std::string>& overrides) {
    const vt::Config config = vt::load_config(kSmall, overrides);
    vt::Simulation sim = vt::build_simulation(config);
    vt::Protocol protocol(config, sim);
    while (!protocol.finished()) protocol.advance();
    return sim;
  };
  const vt::Simulation a = finish({"vibration.duration = 0.02"});
  const vt::Simulation b = finish({"vibration.duration = 0.02", "compaction.max_velocity = 1.0",
                                   "shear.max_velocity = 1.0", "vibration.max_velocity = 1.0"});
  ASSERT_EQ(a.step, b.step);
  EXPECT_TRUE(a.particles.x == b.particles.x && a.particles.vz == b.particles.vz);
  for (int w = 0; w < 6; ++w) EXPECT_EQ(a.cell.wall(w).position, b.cell.wall(w).position);
}

}  // namespace

// compaction.approach_max_velocity: a Yade script's second cap. Fast (0.4
// m/s) until every axis is within approach_within = 10 % of P, then 0.003
// m/s to the end of the compaction: latched at the first step whose stresses
// are all within it, and never released (not even when the error grows
// again, as it does while the walls slow down).
TEST(StageVelocity, SecondCapLatchesWhenEveryAxisIsWithinReach) {
  const vt_test::OneThread one_thread;
  const vt::Config config = vt::load_config(
      kSmall, {"compaction.max_velocity = 0.4", "compaction.approach_max_velocity = 0.003",
               "compaction.approach_within = 0.1"});
  vt::Simulation sim = vt::build_simulation(config);
  vt::Protocol protocol(config, sim);
  const double pressure = config.compaction.pressure;
  std::int64_t latched_at = -1;
  double fastest_before = 0.0, fastest_after = 0.0, error_after = 0.0;
  while (protocol.state.stage == vt::Stage::Compaction && !protocol.state.next_stage_pending) {
    const bool was_approaching = protocol.state.approaching;
    protocol.advance();
    double error = 0.0;
    for (int k = 0; k < 3; ++k) error = std::max(error, std::abs(sim.cell.stress(k) - pressure) / pressure);
    double fastest = 0.0;
    for (int w = 0; w < 6; ++w) fastest = std::max(fastest, std::abs(sim.cell.wall(w).velocity));
    if (was_approaching) {
      ASSERT_TRUE(protocol.state.approaching) << "released at step " << sim.step;
      fastest_after = std::max(fastest_after, fastest);
      error_after = std::max(error_after, error);
    } else {
      fastest_before = std::max(fastest_before, fastest);
      if (protocol.state.approaching) {
        latched_at = sim.step;
        EXPECT_LT(error, 0.1);
      } else {
        EXPECT_GE(error, 0.1) << "not latched at step " << sim.step;
      }
    }
  }
  std::printf("[ measured ] second cap latched at step %lld; fastest wall before %.4g m/s, after "
              "%.4g m/s; largest stress error after %.3g\n",
              static_cast<long long>(latched_at), fastest_before, fastest_after, error_after);
  ASSERT_GT(latched_at, 0);
  EXPECT_DOUBLE_EQ(fastest_before, 0.4);
  EXPECT_LE(fastest_after, 0.003 * (1 + 1e-12));
  EXPECT_GT(fastest_after, 0.5 * 0.003);  // the low cap binds
}
