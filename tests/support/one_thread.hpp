// Runs the engine on one thread for the scope of a test, then restores the
// setting. Tests that step a handful of spheres thousands of times would
// otherwise pay OpenMP's fork/join per loop, more than the work itself; the
// results do not depend on the thread count (fixed static schedules,
// per-particle sums in slot order), which tests of their own check.
#pragma once

#include <omp.h>

namespace vt_test {

class OneThread {
 public:
  OneThread() : saved_(omp_get_max_threads()) { omp_set_num_threads(1); }
  ~OneThread() { omp_set_num_threads(saved_); }
  OneThread(const OneThread&) = delete;
  OneThread& operator=(const OneThread&) = delete;

 private:
  int saved_;
};

}  // namespace vt_test
