// The whole reference experiment of docs/model.md (1200 spheres, three stages,
// ~170,000 steps) in-process: the protocol's criteria hold where the study
// needs them, the results are physically sensible, and the energy ledger
// closes.
#include <gtest/gtest.h>

#include <cmath>

#include <algorithm>
#include <string>

#include "config/config.hpp"
#include "run/experiment.hpp"

namespace {

// The per-stage terms of a run's summary, and its closure with one of them
// left out.
using Term = double vt::RunSummary::StageEnergy::*;
double closure_without(const vt::RunSummary::StageEnergy& e, Term left_out) {
  double sinks = 0.0;
  for (const Term t : {&vt::RunSummary::StageEnergy::energy_kinetic,
                       &vt::RunSummary::StageEnergy::energy_elastic,
                       &vt::RunSummary::StageEnergy::dissipated_viscous,
                       &vt::RunSummary::StageEnergy::dissipated_friction,
                       &vt::RunSummary::StageEnergy::dissipated_damping})
    if (t != left_out) sinks += e.*t;
  return (e.work_boundary - sinks) / e.work_boundary;
}

}  // namespace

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

  // The energy ledger closes below 1 % in every stage.
  ASSERT_EQ(s.energy.size(), 3u);
  for (const auto& e : s.energy) {
    SCOPED_TRACE(e.stage);
    EXPECT_GT(e.work_boundary, 0.0);  // the walls compress the sample, and vibrate it
    EXPECT_LT(std::abs(e.closure_error()), 0.01);
    EXPECT_GE(e.dissipated_viscous, 0.0);
    EXPECT_GE(e.dissipated_friction, 0.0);
    EXPECT_GE(e.dissipated_damping, 0.0);
  }
  EXPECT_EQ(s.energy[0].dissipated_friction, 0.0);  // compaction is frictionless
  EXPECT_LT(s.energy_closure_error_max, 0.01);
  // Left out, each of these terms breaks the 1 % in some stage (the kinetic
  // energy, which a quasi-static run hardly changes, is the impact test's).
  for (const Term t : {&vt::RunSummary::StageEnergy::energy_elastic,
                       &vt::RunSummary::StageEnergy::dissipated_viscous,
                       &vt::RunSummary::StageEnergy::dissipated_friction,
                       &vt::RunSummary::StageEnergy::dissipated_damping}) {
    double worst = 0.0;
    for (const auto& e : s.energy) worst = std::max(worst, std::abs(closure_without(e, t)));
    EXPECT_GT(worst, 0.01);
  }
  // The network at A: a sheared, frictional packing (Z_m above 4 and below
  // the frictionless 6), anisotropic along z, with sliding contacts; and the
  // vibration relaxes its anisotropy.
  const auto value = [](const auto& named, const std::string& name) {
    for (const auto& [key, v] : named)
      if (key == name) return v;
    ADD_FAILURE() << "no " << name;
    return 0.0;
  };
  EXPECT_GT(value(s.network_a, "mechanical_coordination_number"), 4.0);
  EXPECT_LT(value(s.network_a, "mechanical_coordination_number"), 6.0);
  EXPECT_GT(value(s.network_a, "fabric_zz"), 1.0 / 3.0);
  EXPECT_GT(value(s.network_a, "sliding_fraction"), 0.0);
  EXPECT_LT(value(s.network_b, "fabric_anisotropy"), value(s.network_a, "fabric_anisotropy"));
}
