// The imposed strain rate of the walls (docs/model.md section 4): exact, with
// Yade's optional lag, and by Yade's forward-Euler rule.
#include <gtest/gtest.h>
#include <omp.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <numbers>

#include "engine/contact_law.hpp"
#include "engine/servo.hpp"
#include "engine/simulation.hpp"
#include "engine/walls.hpp"
#include "one_thread.hpp"

namespace {

// The reference vibration (docs/model.md section 5) and the step of the reference material at
// f = 0.5: dt = 0.5 r sqrt(rho / E) = 1.58e-5 s.
constexpr double kAv = 0.735;                 // 1/s, strain-rate amplitude
constexpr double kFreq = 125.0;               // Hz
constexpr double kOmega = 2.0 * std::numbers::pi * kFreq;
constexpr double kDt = 1.58e-5;               // s
constexpr double kAd = kAv / kOmega;          // strain amplitude, 9.36e-4

// Compression-positive strain increment of eps_dot = A_v sin(omega t) over
// [t0, t1], integrated exactly.
double sine_increment(double t0, double t1) {
  return kAv / kOmega * (std::cos(kOmega * t0) - std::cos(kOmega * t1));
}

// The imposed length: d(l)/dt = -eps_dot l, so l = l0 exp(-A_d (1 - cos omega t)).
double imposed_length(double l0, double t) {
  return l0 * std::exp(-kAd * (1.0 - std::cos(kOmega * t)));
}

vt::Cell strain_cell() {
  vt::Cell cell = vt::Cell::cube(0.3, vt::WallMode::Stress);
  cell.walls[4].mode = cell.walls[5].mode = vt::WallMode::StrainRate;
  // Off-origin, so "symmetric about the centre" is not "symmetric about 0".
  cell.walls[4].position = 0.02;
  cell.walls[5].position = 0.31;
  return cell;
}

TEST(StrainDrive, FollowsImposedRateExactly) {
  vt::Cell cell = strain_cell();
  const vt::Cell initial = cell;
  const double l0 = cell.length(2), centre = 0.5 * (cell.low(2) + cell.high(2));
  const int steps = static_cast<int>(std::ceil(10.0 / (kFreq * kDt)));   // ten periods
  double worst = 0.0;
  for (int k = 0; k < steps; ++k) {
    const double t0 = k * kDt, t1 = (k + 1) * kDt;
    const double before = cell.length(2);
    vt::strain_step(cell, 2, sine_increment(t0, t1), 0.0, kDt);
    // d(l_z)/dt = eps_dot l_z exactly (to rounding): the length after the
    // step matches the closed form, with no accumulation over ~5000 steps.
    const double rel = cell.length(2) / imposed_length(l0, t1) - 1.0;
    worst = std::max(worst, std::abs(rel));
    ASSERT_LT(std::abs(rel), 1e-12) << "step " << k;
    // The two walls move symmetrically about the fixed centre...
    EXPECT_NEAR(0.5 * (cell.low(2) + cell.high(2)), centre, 1e-13) << "step " << k;
    EXPECT_EQ(cell.walls[4].velocity, -cell.walls[5].velocity);
    // ... and their velocities are those of this step's motion.
    EXPECT_NEAR((cell.walls[5].velocity - cell.walls[4].velocity) * kDt,
                cell.length(2) - before, 1e-15);
  }
  std::printf("[ measured ] strain drive: max |l_z / closed form - 1| = %.3e over %d steps\n",
              worst, steps);
  // After ten whole periods (to within a fraction of a step) the length is back.
  EXPECT_NEAR(cell.length(2) / l0, 1.0, 1e-5);
  // The other axes are not touched by the axial drive.
  for (int w = 0; w < 4; ++w) {
    EXPECT_EQ(cell.walls[w].position, initial.walls[w].position);
    EXPECT_EQ(cell.walls[w].velocity, initial.walls[w].velocity);
  }
}

TEST(StrainDrive, SimulationAppliesTheProtocolIncrementEachStep) {
  // The same drive through Simulation::advance_one_step (one free sphere in
  // the middle, far from every wall, so no wall feels a contact).
  const vt_test::OneThread one_thread;
  vt::Simulation sim;
  sim.particles.resize(1);
  sim.particles.density = 1000.0;
  sim.particles.id[0] = 0;
  sim.cell = strain_cell();
  for (int w = 0; w < 4; ++w) sim.cell.walls[w].mode = vt::WallMode::Fixed;
  sim.particles.set_sphere(0, vt::Vec3(0.15, 0.15, 0.165), 0.01);
  sim.dt = kDt;
  sim.neighbors = vt::NeighborList(0.002);
  const double l0 = sim.cell.length(2);
  const int steps = 2000;
  for (int k = 0; k < steps; ++k) {
    sim.strain_increment = {0.0, 0.0, sine_increment(k * kDt, (k + 1) * kDt)};
    sim.advance_one_step();
    ASSERT_NEAR(sim.cell.length(2) / imposed_length(l0, (k + 1) * kDt), 1.0, 1e-12) << k;
  }
  EXPECT_EQ(sim.cell.length(0), 0.3);
  EXPECT_EQ(sim.cell.length(1), 0.3);
}

TEST(StrainDrive, YadeLagDeliversAbout63PercentAt125Hz) {
  // Yade relaxes the wall velocity towards the target, v += (v_t - v)(1 - 0.99):
  // a first-order lag with time constant tau = dt / (1 - 0.99) = 100 dt.
  // Its gain at omega is 1 / sqrt(1 + (omega tau)^2): with omega tau = 1.24,
  // 0.63 at 125 Hz, what Yade delivers.
  const double lag = 0.99, tau = kDt / (1.0 - lag);
  const double expected = 1.0 / std::sqrt(1.0 + kOmega * tau * kOmega * tau);
  vt::Cell cell = strain_cell();
  const double l0 = cell.length(2);
  const double period_steps = 1.0 / (kFreq * kDt);   // 506.3
  const int settle = static_cast<int>(10 * period_steps);   // 10 periods = 40 tau
  const int measure = static_cast<int>(10 * period_steps);
  double eps_min = 1e9, eps_max = -1e9;
  for (int k = 0; k < settle + measure; ++k) {
    vt::strain_step(cell, 2, sine_increment(k * kDt, (k + 1) * kDt), lag, kDt);
    if (k < settle) continue;
    const double eps = -std::log(cell.length(2) / l0);   // compression positive
    eps_min = std::min(eps_min, eps);
    eps_max = std::max(eps_max, eps);
  }
  const double ratio = 0.5 * (eps_max - eps_min) / kAd;
  std::printf("[ measured ] Yade lag 0.99 at 125 Hz: delivered / imposed amplitude = %.4f "
              "(first-order formula %.4f)\n",
              ratio, expected);
  EXPECT_GT(ratio, 0.60);
  EXPECT_LT(ratio, 0.66);
  EXPECT_NEAR(ratio / expected, 1.0, 0.02);
  // Note: the mean strain is NOT A_d here. Relaxing the wall *velocity* (the
  // length rate, v_target = eps_dot l) rather than the strain rate couples the
  // lagged length with the rate: the mean compression ratchets up by ~1.4 % of
  // A_d per 10 periods (1.7e-4 1/s), as Yade's rule does. Not asserted either
  // way; the amplitude is what this option is for.
  // Still symmetric about the centre.
  EXPECT_NEAR(0.5 * (cell.low(2) + cell.high(2)), 0.165, 1e-13);

  // Without the lag (the default) the full amplitude is delivered, about the
  // imposed mean A_d, with no ratchet.
  vt::Cell exact = strain_cell();
  double ex_min = 1e9, ex_max = -1e9, ex_sum = 0.0;
  for (int k = 0; k < settle + measure; ++k) {
    vt::strain_step(exact, 2, sine_increment(k * kDt, (k + 1) * kDt), 0.0, kDt);
    if (k < settle) continue;
    const double eps = -std::log(exact.length(2) / l0);
    ex_min = std::min(ex_min, eps);
    ex_max = std::max(ex_max, eps);
    ex_sum += eps;
  }
  EXPECT_NEAR(0.5 * (ex_max - ex_min) / kAd, 1.0, 1e-4);
  EXPECT_NEAR(ex_sum / measure / kAd, 1.0, 1e-3);
}

}  // namespace

// servo.strain_rule = "yade": Yade's TriaxialStressController moves each
// strain-controlled wall at half the rate times the current length, so the
// length shrinks by the factor 1 - eps_dot dt per step (forward Euler), and
// after n steps by (1 - eps_dot dt)^n, not exp(-n eps_dot dt). The shear's
// rate and step: their difference is 1.3e-10 of the length after 63,000
// steps (1 % strain), many ulps; the walls stay symmetric.
TEST(StrainDrive, YadeRuleIsForwardEulerOnTheLength) {
  constexpr double rate = 0.01, increment = rate * kDt;
  constexpr int steps = 63'000;
  vt::Cell exact = strain_cell(), yade = strain_cell();
  const double l0 = exact.length(2);
  for (int k = 0; k < steps; ++k) {
    const double before = yade.length(2);
    vt::strain_step(exact, 2, increment, 0.0, kDt);
    vt::strain_step(yade, 2, increment, 0.0, kDt, true);
    if (k == 0) EXPECT_NEAR(yade.length(2), before * (1.0 - increment), 1e-17);
    ASSERT_NEAR(yade.walls[5].velocity, -yade.walls[4].velocity, 1e-18);
  }
  // (1 - e dt)^n through log1p: 1 - e dt itself would round e dt by 7e-10.
  const double euler = l0 * std::exp(steps * std::log1p(-increment));
  const double exponential = l0 * std::exp(-increment * steps);
  std::printf("[ measured ] after %d steps: exact rule %.17g m (exp %.17g), Yade's %.17g m "
              "((1 - e dt)^n %.17g)\n", steps, exact.length(2), exponential, yade.length(2), euler);
  EXPECT_NEAR(exact.length(2), exponential, 1e-13 * l0);
  EXPECT_NEAR(yade.length(2), euler, 1e-13 * l0);
  // Not vacuous: the two rules part by far more than the tolerance.
  EXPECT_GT(std::abs(euler - exponential), 100e-13 * l0);
}
