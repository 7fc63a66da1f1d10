// The thread tuner (run/thread_tuner.hpp) driven by a clock of its own:
// steps whose cost depends on the thread count, as on an idle machine (more
// threads faster) or beside another process (fewer faster). It must keep
// the faster count, come back when the other work ends, never touch a count
// the user fixed, and count the time a busy spell took.
#include "run/thread_tuner.hpp"

#include <gtest/gtest.h>
#include <omp.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <functional>
#include <string>
#include <vector>

namespace {

using Clock = vt::ThreadTuner::Clock;

// Steps `steps` times at a cost per step set by the current thread count;
// returns the notes given.
struct Machine {
  vt::ThreadTuner tuner;
  Clock::time_point now;
  std::vector<std::string> notes;
  std::vector<int> counts;  // the count of every step

  explicit Machine(vt::ThreadPlan plan, Clock::time_point start = Clock::time_point{})
      : tuner(plan, start), now(start) {}
  void run(std::int64_t steps, const std::function<double(int)>& seconds_per_step) {
    for (std::int64_t s = 0; s < steps; ++s) {
      const int threads = omp_get_max_threads();
      counts.push_back(threads);
      now += std::chrono::duration_cast<Clock::duration>(
          std::chrono::duration<double>(seconds_per_step(threads)));
      if (std::string note = tuner.after_step(now); !note.empty()) notes.push_back(note);
    }
  }
};

struct SavedThreads {
  int saved = omp_get_max_threads();
  ~SavedThreads() { omp_set_num_threads(saved); }
};

// 1 ms a step on two threads, 1.6 ms on one: the idle machine.
double idle(int threads) { return threads >= 2 ? 1e-3 : 1.6e-3; }
// Beside a busy process: two threads stall each other, one runs alone.
double busy(int threads) { return threads >= 2 ? 4e-3 : 1.6e-3; }

TEST(ThreadTuner, KeepsTheBudgetWhenMoreThreadsAreFaster) {
  const SavedThreads saved;
  Machine m({2, true, "test"});
  m.run(20000, idle);  // 20 s
  EXPECT_EQ(m.tuner.threads(), 2);
  EXPECT_EQ(m.tuner.report().switches, 0);
  EXPECT_TRUE(m.notes.empty());
  // Probes at one thread are windows of their own, and rare.
  std::size_t on_one = 0;
  for (const int c : m.counts) on_one += c == 1;
  EXPECT_GT(on_one, 0u) << "one thread was never tried";
  EXPECT_LT(on_one, m.counts.size() / 20) << "probing costs more than 5 % of the steps";
}

TEST(ThreadTuner, DropsToFewerThreadsBesideABusyProcessAndComesBack) {
  const SavedThreads saved;
  Machine m({2, true, "test"});
  m.run(2000, busy);
  EXPECT_EQ(m.tuner.threads(), 1) << "within 2000 steps (3 s)";
  ASSERT_EQ(m.notes.size(), 1u);
  EXPECT_NE(m.notes[0].find("1 thread ran faster than 2"), std::string::npos) << m.notes[0];
  // The other process ends: a later probe finds two threads faster again.
  m.run(20000, idle);
  EXPECT_EQ(m.tuner.threads(), 2);
  EXPECT_EQ(m.tuner.report().switches, 2);
  EXPECT_EQ(m.tuner.report().threads_final, 2);
  EXPECT_EQ(m.notes.size(), 1u) << "the note is given once per run";
}

TEST(ThreadTuner, DropsWhenABusyProcessStartsMidRun) {
  const SavedThreads saved;
  Machine m({2, true, "test"});
  m.run(10000, idle);  // long enough for the probes to space out
  ASSERT_EQ(m.tuner.threads(), 2);
  m.run(1500, busy);   // 6 s at two threads: the spell's own probes find one faster
  EXPECT_EQ(m.tuner.threads(), 1);
  EXPECT_GT(m.tuner.report().oversubscribed_seconds, 0.0);
}

TEST(ThreadTuner, NeverChangesACountTheUserFixed) {
  const SavedThreads saved;
  Machine m({2, false, "--threads"});
  m.run(20000, busy);
  for (const int c : m.counts) ASSERT_EQ(c, 2);
  EXPECT_EQ(m.tuner.report().switches, 0);
}

TEST(ThreadTuner, CountsTheTimeABusySpellTookAndSaysSoOnce) {
  const SavedThreads saved;
  Machine m({2, false, "--threads"});
  m.run(2000, idle);
  EXPECT_EQ(m.tuner.report().oversubscribed_seconds, 0.0);
  // One second at four times the cost: about 0.75 s lost.
  m.run(250, [](int) { return 4e-3; });
  m.run(2000, idle);
  EXPECT_NEAR(m.tuner.report().oversubscribed_seconds, 0.75, 0.1);
  ASSERT_EQ(m.notes.size(), 1u);
  EXPECT_NE(m.notes[0].find("4.0x slower"), std::string::npos) << m.notes[0];
  EXPECT_NE(m.notes[0].find("--threads"), std::string::npos) << m.notes[0];
}

TEST(ThreadTuner, AWindowLastsItsMinimumTimeAndSteps) {
  const SavedThreads saved;
  // Long steps: a window is kWindowSteps steps; short ones: kWindowSeconds.
  for (const double cost : {1.0, 1e-5}) {
    Machine m({2, false, "test"});
    const auto window = [&](double c) {
      return std::max<std::int64_t>(vt::ThreadTuner::kWindowSteps,
                                    static_cast<std::int64_t>(std::ceil(vt::ThreadTuner::kWindowSeconds / c)));
    };
    m.run(10 * window(cost), [&](int) { return cost; });
    m.run(window(3 * cost) - 1, [&](int) { return 3 * cost; });
    EXPECT_EQ(m.tuner.report().oversubscribed_seconds, 0.0) << "a window is not over yet";
    m.run(1, [&](int) { return 3 * cost; });
    EXPECT_GT(m.tuner.report().oversubscribed_seconds, 0.0) << cost;
  }
}

TEST(ThreadTuner, LeavesOpenMPsCountAloneWithoutAPlan) {
  const SavedThreads saved;
  omp_set_num_threads(3);
  Machine m({0, true, ""});
  m.run(5000, busy);
  EXPECT_EQ(omp_get_max_threads(), 3);
  EXPECT_EQ(m.tuner.threads(), 3);
}

}  // namespace
