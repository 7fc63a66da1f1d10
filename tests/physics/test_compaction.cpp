// The stress servo on the reference compaction (docs/model.md section 4): it converges to the
// protocol's criteria, and holds the walls still once there. Yade's rule
// without the dashpots in the wall stiffness does not converge on this
// material, which is why the term exists.
#include <gtest/gtest.h>

#include <cmath>

#include "config/config.hpp"
#include "observe/macroscopic.hpp"
#include "protocol/protocol.hpp"
#include "run/experiment.hpp"
#include "setup/specimen.hpp"

TEST(Compaction, ServoConvergesOnTheReferenceSample) {
  vt::Config config;
  vt::Simulation sim = vt::build_simulation(config);
  vt::Protocol protocol(config, sim);
  while (!protocol.advance()) {
  }
  ASSERT_EQ(protocol.state.stage, vt::Stage::Compaction);
  ASSERT_TRUE(protocol.state.next_stage_pending);

  const double p = config.compaction.pressure;
  EXPECT_LT(protocol.state.compaction_stress_error, 1e-3);
  EXPECT_LT(protocol.state.compaction_unbalanced, 0.01);
  EXPECT_LT(static_cast<double>(sim.step) * sim.dt, 1.0) << "converged, but slowly";
  // The protocol's switch happened on the state we see.
  for (int k = 0; k < 3; ++k)
    EXPECT_LT(std::abs(sim.cell.stress(k) - p) / p, 1e-3) << "axis " << k;
  EXPECT_EQ(sim.friction, config.particles.compaction_friction);
  // A real packing: solid fraction of a frictionless random packing.
  const vt::Macroscopic d = vt::measure(sim, protocol.state.reference_length, p);
  EXPECT_GT(1.0 - d.porosity, 0.58);
  EXPECT_LT(1.0 - d.porosity, 0.66);
  EXPECT_GT(d.coordination_number, 5.0);

  // Hold: keep servoing all six walls (friction on, as in the shear); the
  // stresses stay at P and the walls creep, they do not chatter at the
  // velocity limit. Switching friction on jolts the packing for a few
  // hundred steps (up to ~0.3 %); after that the servo keeps it within
  // 0.1 % and it settles. (Without friction the packing keeps rearranging
  // and single events reach about 1 % for a few steps.)
  // The shear begins with the next step: friction on, reference lengths set.
  const double lz = sim.cell.length(2);
  protocol.advance();
  EXPECT_EQ(protocol.state.stage, vt::Stage::Shear);
  EXPECT_EQ(protocol.state.reference_length[2], lz);
  EXPECT_EQ(sim.friction, config.particles.friction);
  for (int w : {4, 5}) sim.cell.walls[w].mode = vt::WallMode::Stress;
  double max_speed = 0.0, max_error_after_jolt = 0.0;
  for (int s = 0; s < 3000; ++s) {
    sim.advance_one_step();
    for (const vt::Wall& w : sim.cell.walls) max_speed = std::max(max_speed, std::abs(w.velocity));
    for (int k = 0; k < 3; ++k)
      if (s >= 500)
        max_error_after_jolt =
            std::max(max_error_after_jolt, std::abs(sim.cell.stress(k) - p) / p);
  }
  EXPECT_LT(max_speed, 0.005 * config.servo.max_velocity);
  EXPECT_LT(max_error_after_jolt, 1e-3);
  for (int k = 0; k < 3; ++k)
    EXPECT_LT(std::abs(sim.cell.stress(k) - p) / p, 1e-4) << "axis " << k << " after holding";
}

TEST(Compaction, YadeRuleWithoutDashpotsDoesNotConvergeHere) {
  vt::Config config;
  config.servo.count_dashpots = false;
  config.compaction.max_time = 0.5;  // the servo above needs about 0.3 s
  vt::Simulation sim = vt::build_simulation(config);
  vt::Protocol protocol(config, sim);
  try {
    while (protocol.state.stage == vt::Stage::Compaction) protocol.advance();
    ADD_FAILURE() << "Yade's rule converged";
  } catch (const vt::BlowUp& e) {
    ADD_FAILURE() << "expected non-convergence, got a blow-up: " << e.what();
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find("did not converge"), std::string::npos) << e.what();
  }
  // It chatters: walls still move at a large fraction of the velocity
  // limit (about 0.4 m/s, as Yade does on this case).
  double max_speed = 0.0;
  for (const vt::Wall& w : sim.cell.walls) max_speed = std::max(max_speed, std::abs(w.velocity));
  EXPECT_GT(max_speed, 0.25 * config.servo.max_velocity);
}
