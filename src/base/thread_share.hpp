// Static ownership of work inside an OpenMP parallel region. Every loop of
// the time step gives each thread the same contiguous share of the items
// (particles, slots, blocks) from one formula, so the code says explicitly
// which thread owns what, and per-thread partial results (a maximum, a
// count) can be returned to the caller that combines them. Called outside a
// parallel region, the one thread owns everything.
#pragma once

#include <algorithm>
#include <cstddef>

#include <omp.h>

namespace vt {

struct ItemRange {
  std::size_t begin, end;
};

// The calling thread's share of n items, cut in whole units of `grain`
// items (a vector width, a cache line) so that threads never share one.
inline ItemRange thread_share(std::size_t n, std::size_t grain = 8) {
  const auto threads = static_cast<std::size_t>(omp_get_num_threads());
  const auto t = static_cast<std::size_t>(omp_get_thread_num());
  const std::size_t units = (n + grain - 1) / grain;
  const std::size_t per_thread = units / threads, extra = units % threads;
  const std::size_t first = t * per_thread + std::min(t, extra);
  const std::size_t count = per_thread + (t < extra ? 1 : 0);
  return {std::min(n, first * grain), std::min(n, (first + count) * grain)};
}

}  // namespace vt
