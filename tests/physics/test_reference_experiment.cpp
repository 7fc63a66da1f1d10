// The whole reference experiment of SPEC.md (1200 spheres, three stages,
// ~170,000 steps) in-process: the protocol's criteria hold where the study
// needs them, and the results are physically sensible.
#include <gtest/gtest.h>

#include <cmath>

#include "vibrotriax/config.hpp"
#include "vibrotriax/experiment.hpp"

TEST(ReferenceExperiment, MeetsTheProtocolCriteriaAndLosesStrengthUnderVibration) {
  const vt::Config config = vt::load_config(std::string(VT_SOURCE_DIR) + "/configs/paper.toml");
  const vt::RunSummary s = vt::run_experiment(config, vt::RunOptions{});
  const double p = config.compaction.pressure;

  ASSERT_EQ(s.status, "completed");
  ASSERT_EQ(s.stages.size(), 3u);
  EXPECT_EQ(s.stages[0].name, "compaction");
  EXPECT_EQ(s.stages[1].name, "shear");
  EXPECT_EQ(s.stages[2].name, "vibration");
  // Compaction: every axis within 0.1 % of P, unbalanced force below 0.01.
  EXPECT_LT(s.compaction_stress_error, 1e-3);
  EXPECT_LT(s.compaction_unbalanced, 0.01);
  // Shear to eps_z = -2 % at eps_dot = 0.01 1/s: 2 s of simulated time.
  EXPECT_NEAR(s.eps_z_a, -0.02, 1e-6);
  EXPECT_NEAR(s.stages[1].sim_seconds, 2.0, 0.01);
  EXPECT_NEAR(s.stages[2].sim_seconds, 0.4, 1e-4);
  // The lateral walls hold P within 1 % (time-averaged) in shear and vibration.
  EXPECT_NEAR(s.lateral_stress_shear, p, 0.01 * p);
  EXPECT_NEAR(s.lateral_stress_final, p, 0.01 * p);
  // A frictional (mu = 0.3) packing mobilises a friction angle of a few tens
  // of degrees at 2 % axial strain, and vibration lowers the axial stress.
  EXPECT_GT(s.phi_a_deg, 15.0);
  EXPECT_LT(s.phi_a_deg, 35.0);
  EXPECT_LT(s.delta_phi_deg, 0.0);
  EXPECT_GT(s.sigma_z_a, p);
  EXPECT_NEAR(s.phi_a_deg,
              std::asin((s.sigma_z_a - p) / (s.sigma_z_a + p)) * 180.0 / M_PI, 1e-12);
  // The sample dilates in shear (eps_v > 0: volume increase, strains are
  // compression negative).
  EXPECT_GT(s.eps_v_a, 0.0);
}
