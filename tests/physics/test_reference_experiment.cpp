// The whole reference experiment of docs/model.md (1200 spheres, three stages,
// ~170,000 steps) in-process: the protocol's criteria hold where the study
// needs them, the results are physically sensible, and the energy ledger
// closes.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>

#include <algorithm>
#include <string>

#include <numbers>
#include <vector>

#include "config/config.hpp"
#include "observe/dynamic_response.hpp"
#include "one_thread.hpp"
#include "protocol/protocol.hpp"
#include "run/experiment.hpp"
#include "setup/specimen.hpp"
#include "vibration_series.hpp"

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

// vibration.mode = "axial_stress" on the reference specimen, 20 kPa about
// sigma_z,A: the servo's lag alone delivers about 0.87 of the swing at
// 125 Hz; the per-period gain brings each period's first harmonic of
// sigma_z to the asked amplitude within 2 % from the third period on, at
// 50, 125 and 250 Hz (one point A, three vibrations from it).
TEST(ReferenceExperiment, AxialStressDeliversItsAmplitudeFromTheThirdPeriodOn) {
  const vt_test::OneThread one_thread;
  const double s = 2e4;
  const vt::Config base = vt::load_config(
      std::string(VT_SOURCE_DIR) + "/configs/paper.toml",
      {"vibration.mode=\"axial_stress\"", "vibration.stress_amplitude=2e4"});
  vt::Simulation at_a = vt::build_simulation(base);
  vt::Protocol to_a(base, at_a);
  while (!(to_a.state.stage == vt::Stage::Shear && to_a.state.next_stage_pending)) to_a.advance();
  for (const double f : {50.0, 125.0, 250.0}) {
    SCOPED_TRACE(f);
    const int periods = 6;
    vt::Config config = base;
    config.vibration.frequency = f;
    config.vibration.duration = periods / f;
    config.vibration.window_periods = 1.0;
    vt::Simulation sim = at_a;
    vt::Protocol protocol(config, sim, to_a.state);
    const vt_test::StressSeries z = vt_test::vibration_sigma_z(protocol, sim);
    const std::vector<double>& t = z.t;
    const std::vector<double>& sigma = z.sigma_z;
    const double omega = 2.0 * std::numbers::pi * f;
    for (int k = 2; k < periods; ++k) {
      std::vector<double> tk, sk;
      for (std::size_t i = 0; i < t.size(); ++i)
        if (t[i] >= k / f && t[i] < (k + 1) / f) tk.push_back(t[i]), sk.push_back(sigma[i]);
      ASSERT_GT(tk.size(), 100u) << "period " << k;
      EXPECT_NEAR(vt::first_harmonic(tk, sk, omega).amplitude, s, 0.02 * s) << "period " << k;
    }
    // It had to correct: the gain is well above 1.
    EXPECT_GT(protocol.state.stress_amplitude.gain, 1.05);
    std::printf("axial_stress at %g Hz: the commanded amplitude's gain %.4f\n", f,
                protocol.state.stress_amplitude.gain);
  }
}
