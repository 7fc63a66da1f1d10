// The ring-down analysis (observe/ring_down.hpp) on signals whose mode is
// known: a damped sine, with a faster-decaying higher mode, a drift and an
// offset on top, as a pulsed specimen's axial stress has them.
#include <gtest/gtest.h>

#include <cmath>
#include <numbers>
#include <vector>

#include "observe/ring_down.hpp"

namespace {

struct Signal {
  std::vector<double> t, y;
};

Signal damped(double f, double zeta, double seconds, double dt, double second_mode = 0.0) {
  Signal s;
  const double w = 2.0 * std::numbers::pi * f;
  for (double t = 0.0; t <= seconds; t += dt) {
    s.t.push_back(t);
    s.y.push_back(4e4 + 3e3 * t + std::exp(-zeta * w * t) * std::sin(w * std::sqrt(1 - zeta * zeta) * t + 0.4) +
                  second_mode * std::exp(-3.0 * zeta * 2.7 * w * t) * std::sin(2.7 * w * t));
  }
  return s;
}

}  // namespace

TEST(RingDown, FindsTheModeAndItsDampingRatio) {
  for (const double zeta : {0.01, 0.05, 0.12}) {
    SCOPED_TRACE(zeta);
    const double f = 480.0;
    const Signal s = damped(f, zeta, 0.06, 1.6e-5, 0.3);
    const vt::RingDown r = vt::analyse_ring_down(s.t, s.y);
    // The damped frequency f sqrt(1 - zeta^2) is what a record shows.
    EXPECT_NEAR(r.frequency, f * std::sqrt(1 - zeta * zeta), 0.005 * f);
    EXPECT_NEAR(r.damping_ratio, zeta, 0.08 * zeta);
    EXPECT_NEAR(r.cycles, r.frequency * (s.t.back() - s.t.front()), 1e-9 * r.cycles);
  }
}

TEST(RingDown, ATooShortRecordGivesNothing) {
  const Signal s = damped(480.0, 0.05, 1e-4, 1.6e-5);
  const vt::RingDown r = vt::analyse_ring_down(s.t, s.y);
  EXPECT_EQ(r.frequency, 0.0);
  EXPECT_EQ(r.damping_ratio, 0.0);
}

TEST(RingDown, AnOverdampedRelaxationDoesNotRing) {
  // A response that only relaxes (a first-order decay over 1 ms, as a
  // weakly held lateral pair gives) has no mode: no peak inside the scan
  // with a damping ratio below 1.
  Signal s;
  for (double t = 0.0; t <= 0.05; t += 1.6e-5) {
    s.t.push_back(t);
    s.y.push_back(4e4 + 160.0 * std::exp(-t / 1e-3));
  }
  const vt::RingDown r = vt::analyse_ring_down(s.t, s.y);
  EXPECT_FALSE(r.rang()) << r.frequency << " Hz, zeta " << r.damping_ratio;
  // The damped sines of the test above do ring.
  EXPECT_TRUE(vt::analyse_ring_down(damped(480.0, 0.12, 0.06, 1.6e-5).t,
                                    damped(480.0, 0.12, 0.06, 1.6e-5).y).rang());
}
