#include "bench/bench_harness.hpp"

#include <sys/resource.h>

#include <cstdlib>

namespace vt::cli {

const char* simd_isa() {
#if defined(VIBROTRIAX_SCALAR)
  return "none (scalar build, auto-vectorisation off)";
#elif defined(__AVX512F__)
  return "AVX-512 (8 doubles)";
#elif defined(__AVX2__)
  return "AVX2 (4 doubles)";
#elif defined(__SSE2__)
  return "SSE2 (2 doubles)";
#else
  return "none";
#endif
}

std::int64_t peak_rss_bytes() {
  rusage usage{};
  getrusage(RUSAGE_SELF, &usage);
  return static_cast<std::int64_t>(usage.ru_maxrss) * 1024;  // KiB on Linux
}

double cpu_seconds() {
  rusage usage{};
  getrusage(RUSAGE_SELF, &usage);
  auto seconds = [](const timeval& t) {
    return static_cast<double>(t.tv_sec) + 1e-6 * static_cast<double>(t.tv_usec);
  };
  return seconds(usage.ru_utime) + seconds(usage.ru_stime);
}

double load_average() {
  double load[1] = {0.0};
  return getloadavg(load, 1) == 1 ? load[0] : -1.0;
}

}  // namespace vt::cli
