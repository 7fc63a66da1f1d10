// The vibrations of docs/model.md section 7 on configs/small.toml, stepped through the
// protocol: another axis vibrating (the z walls still at their point-A
// position, the third pair at P, the driven pair on its closed-form law),
// the stress-controlled cycle (sigma_z on its target), and the permanent
// strains of the summary.
#include <gtest/gtest.h>

#include <cmath>
#include <numbers>
#include <string>
#include <vector>

#include "config/config.hpp"
#include "observe/dynamic_response.hpp"
#include "one_thread.hpp"
#include "protocol/protocol.hpp"
#include "run/run_summary.hpp"
#include "setup/specimen.hpp"

namespace {

const std::string kSmall = std::string(VT_SOURCE_DIR) + "/configs/small.toml";

struct Vibrated {
  vt::Config config;
  vt::Simulation sim;
  std::array<double, 6> walls_at_a{};
  double sigma_z_a = 0.0;
  // Per vibration step: time since A, the walls' positions, the stresses.
  std::vector<double> t, sigma_x, sigma_y, sigma_z, length_x;
  std::vector<std::array<double, 6>> walls;
  vt::ProtocolState state;
};

// The small experiment to its end, recording every vibration step.
Vibrated run_small(const std::vector<std::string>& overrides) {
  const vt_test::OneThread one_thread;
  Vibrated v;
  v.config = vt::load_config(kSmall, overrides);
  v.sim = vt::build_simulation(v.config);
  vt::Protocol protocol(v.config, v.sim);
  while (!protocol.finished()) {
    protocol.advance();
    const vt::ProtocolState& st = protocol.state;
    if (st.stage == vt::Stage::Shear && st.next_stage_pending) {
      for (int w = 0; w < 6; ++w) v.walls_at_a[static_cast<std::size_t>(w)] = v.sim.cell.wall(w).position;
      v.sigma_z_a = st.sigma_z_a;
    }
    if (st.stage != vt::Stage::Vibration) continue;
    // The stresses the step measured: forces at its start, time t - dt.
    v.t.push_back(protocol.stage_time());
    v.sigma_x.push_back(v.sim.cell.stress(0));
    v.sigma_y.push_back(v.sim.cell.stress(1));
    v.sigma_z.push_back(v.sim.cell.stress(2));
    v.length_x.push_back(v.sim.cell.length(0));
    std::array<double, 6> positions{};
    for (int w = 0; w < 6; ++w) positions[static_cast<std::size_t>(w)] = v.sim.cell.wall(w).position;
    v.walls.push_back(positions);
  }
  v.state = protocol.state;
  return v;
}

double mean(const std::vector<double>& x) {
  double s = 0.0;
  for (const double v : x) s += v;
  return s / static_cast<double>(x.size());
}

TEST(VibrationAxis, XVibratesOnItsLawWhileTheZWallsHoldAndYKeepsP) {
  const Vibrated v = run_small({"vibration.axis=\"x\""});
  ASSERT_GT(v.t.size(), 1000u);
  const double pressure = v.config.compaction.pressure;
  const double omega = 2.0 * std::numbers::pi * v.config.vibration.frequency;
  const double a_d = v.config.vibration.amplitude / omega;
  const double l0 = v.walls_at_a[1] - v.walls_at_a[0];
  double worst_law = 0.0;
  for (std::size_t k = 0; k < v.t.size(); ++k) {
    // The z walls do not move at all after A.
    ASSERT_EQ(v.walls[k][4], v.walls_at_a[4]) << "step " << k;
    ASSERT_EQ(v.walls[k][5], v.walls_at_a[5]) << "step " << k;
    // l_x = l_x,A exp(-A_d (1 - cos omega t)), integrated exactly each step.
    const double expected = l0 * std::exp(-a_d * (1.0 - std::cos(omega * v.t[k])));
    worst_law = std::max(worst_law, std::abs(v.length_x[k] / expected - 1.0));
  }
  EXPECT_LT(worst_law, 1e-12);
  // The x walls do move, by the strain amplitude.
  double max_strain = 0.0;
  for (const double l : v.length_x) max_strain = std::max(max_strain, -std::log(l / l0));
  EXPECT_NEAR(max_strain, 2.0 * a_d, 0.02 * a_d);
  // sigma_y stays at P (the servo's mean over the vibration), while sigma_x
  // swings with the imposed strain.
  EXPECT_NEAR(mean(v.sigma_y), pressure, 0.02 * pressure);
  const vt::Harmonic x = vt::first_harmonic(v.t, v.sigma_x, omega);
  const vt::Harmonic y = vt::first_harmonic(v.t, v.sigma_y, omega);
  EXPECT_GT(x.amplitude, 5.0 * y.amplitude);
}

TEST(VibrationMode, AxialStressKeepsSigmaZOnItsTarget) {
  const double s = 1.2e4;  // Pa, 0.3 P
  const Vibrated v = run_small({"vibration.mode=\"axial_stress\"", "vibration.stress_amplitude=1.2e4"});
  ASSERT_GT(v.t.size(), 1000u);
  const double omega = 2.0 * std::numbers::pi * v.config.vibration.frequency;
  // The servo follows sigma_z,A + S sin(omega t): the first harmonic of
  // sigma_z at f_v has amplitude S and its mean is sigma_z,A, within the
  // servo's lag (it reacts to the error of the step before).
  const vt::Harmonic z = vt::first_harmonic(v.t, v.sigma_z, omega);
  EXPECT_NEAR(z.amplitude, s, 0.05 * s);
  EXPECT_NEAR(z.mean, v.sigma_z_a, 0.05 * s);
  double error = 0.0;
  for (std::size_t k = 0; k < v.t.size(); ++k)
    error += std::abs(v.sigma_z[k] - (v.sigma_z_a + s * std::sin(omega * (v.t[k] - v.sim.dt))));
  EXPECT_LT(error / static_cast<double>(v.t.size()), 0.1 * s);
  // The lateral walls keep P.
  EXPECT_NEAR(mean(v.sigma_x), v.config.compaction.pressure, 0.02 * v.config.compaction.pressure);
}

TEST(PermanentStrain, TheImposedWaveShiftsTheMeanAxialStrainByItsAmplitude) {
  // eps_dot = A_v sin(omega t) from A: eps_z - eps_z,A = -A_d (1 - cos omega t),
  // whose mean over whole periods is -A_d: the strain-rate mode's permanent
  // axial strain is the imposed one, to the window's sampling.
  const Vibrated v = run_small({});
  const vt::ProtocolState& st = v.state;
  ASSERT_GT(st.window_steps, 0);
  const double window_steps = static_cast<double>(st.window_steps);
  const double permanent_axial = st.window_eps_z_sum / window_steps - st.eps_z_a;
  const double a_d = v.config.vibration.amplitude /
                     (2.0 * std::numbers::pi * v.config.vibration.frequency);
  EXPECT_NEAR(permanent_axial, -a_d, 0.01 * a_d);
  // The volumetric one is the sample's response: the window mean of eps_v
  // less eps_v at A, which the summary reports.
  const double permanent_volumetric = st.window_eps_v_sum / window_steps - st.eps_v_a;
  vt::RunRecord record;
  const vt::RunSummary summary = vt::summarize_completed(v.config, v.sim, st, record, 1.0, 1);
  EXPECT_EQ(summary.permanent_axial_strain, permanent_axial);
  EXPECT_EQ(summary.permanent_volumetric_strain, permanent_volumetric);
  EXPECT_GT(permanent_volumetric, 0.0) << "the vibrated sample dilates (eps = ln(l / L))";
}

}  // namespace
