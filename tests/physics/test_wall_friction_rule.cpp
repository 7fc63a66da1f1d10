// cell.wall_friction_rule: a sphere-wall contact's friction. "wall" keeps
// cell.wall_friction in every stage; "yade" takes the smaller of it and the
// stage's sphere friction, as Yade's contacts take the smaller of their two
// materials' friction angles (Ip2, and setContactFriction between stages,
// which leaves the walls' material as it is). The small experiment with
// rough walls (0.5), frictionless compaction and mu = 0.3 in shear, stepped
// through the protocol: the coefficient the wall kernel is given, and the
// tangential forces the wall contacts then carry.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <string>

#include "config/config.hpp"
#include "one_thread.hpp"
#include "protocol/protocol.hpp"
#include "setup/specimen.hpp"

namespace {

struct StageFriction {
  double compaction = -1.0, shear = -1.0;  // the walls' coefficient in each stage
  double compaction_ft = 0.0;              // the largest wall-contact |F_t| in compaction, N
};

StageFriction wall_friction_by_stage(const std::string& rule) {
  const vt_test::OneThread one_thread;
  const vt::Config config = vt::load_config(
      std::string(VT_SOURCE_DIR) + "/configs/small.toml",
      {"cell.wall_friction = 0.5", "particles.compaction_friction = 0.0", "particles.friction = 0.3",
       "cell.wall_friction_rule = \"" + rule + "\""});
  vt::Simulation sim = vt::build_simulation(config);
  vt::Protocol protocol(config, sim);
  StageFriction seen;
  while (protocol.state.stage != vt::Stage::Shear || sim.step - protocol.state.stage_start_step < 100) {
    protocol.advance();
    if (protocol.state.stage == vt::Stage::Compaction) {
      seen.compaction = sim.wall_friction;
      const vt::WallContacts& wc = sim.wall_contacts;
      for (std::size_t c = 0; c < wc.size(); ++c)
        seen.compaction_ft = std::max(seen.compaction_ft, std::hypot(wc.ftx[c], wc.fty[c], wc.ftz[c]));
    } else {
      seen.shear = sim.wall_friction;
    }
  }
  return seen;
}

}  // namespace

TEST(WallFrictionRule, WallKeepsItsOwnCoefficientInEveryStage) {
  const StageFriction seen = wall_friction_by_stage("wall");
  EXPECT_EQ(seen.compaction, 0.5);
  EXPECT_EQ(seen.shear, 0.5);
  EXPECT_GT(seen.compaction_ft, 0.0);  // rough walls in a frictionless compaction
}

TEST(WallFrictionRule, YadeTakesTheSmallerOfTheWallsAndTheSpheres) {
  const StageFriction seen = wall_friction_by_stage("yade");
  EXPECT_EQ(seen.compaction, 0.0);  // min(0.5, compaction_friction 0)
  EXPECT_EQ(seen.shear, 0.3);       // min(0.5, friction 0.3)
  EXPECT_EQ(seen.compaction_ft, 0.0);
}
