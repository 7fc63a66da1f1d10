// The periods table of results.h5 reads the vibrated axis (vibration.axis):
// each whole period's strain amplitude is the imposed A_v / (2 pi f_v) on
// that axis, whichever it is, and the periods' mean stress is that axis's.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdint>
#include <cstring>
#include <numbers>
#include <string>
#include <vector>

#include "cli_test_support.hpp"
#include "h5_contents.hpp"

namespace {

using namespace vt_cli_test;

// A dataset's raw bytes as values of type T (the series' doubles, its
// integer columns' int64).
template <class T = double>
std::vector<T> column(const H5Contents& h5, const std::string& name) {
  const auto& bytes = h5.bytes.at(name);
  std::vector<T> values(bytes.size() / sizeof(T));
  std::memcpy(values.data(), bytes.data(), bytes.size());
  return values;
}

}  // namespace

TEST(PeriodsTable, ReadsTheVibratedAxis) {
  const double omega = 2.0 * std::numbers::pi * 125.0, imposed = 0.735 / omega;
  for (const char* axis : {"z", "x", "y"}) {
    SCOPED_TRACE(axis);
    const ScratchDir dir;
    const std::string out = dir.file("out");
    const CliResult r =
        run_cli(dir, {"run", kSmallConfig, "--out", out, "--quiet", "--threads", "1", "--set",
                      std::string("vibration.axis=\"") + axis + "\""});
    ASSERT_EQ(r.code, 0) << r;
    const H5Contents h5 = read_h5_contents(out + "/results.h5");
    const std::vector<double> strain = column(h5, "periods/eps_z_amplitude");
    const std::vector<double> stress = column(h5, "periods/sigma_z_mean");
    const std::vector<std::int64_t> phase = column<std::int64_t>(h5, "series/phase");
    ASSERT_GE(strain.size(), 4u);
    // The strain-controlled axis follows its law exactly: each period's
    // first harmonic is the imposed amplitude (to the fit's sampling).
    for (std::size_t k = 0; k < strain.size(); ++k)
      EXPECT_NEAR(strain[k], imposed, 0.02 * imposed) << "period " << k;
    // The periods' mean stress is the vibrated axis's, over the vibration's
    // samples, and none of the other two axes'.
    double periods_mean = 0.0;
    for (const double s_k : stress) periods_mean += s_k / static_cast<double>(stress.size());
    for (const char* other : {"x", "y", "z"}) {
      const std::vector<double> sigma = column(h5, std::string("series/sigma_") + other);
      double sum = 0.0;
      int n = 0;
      for (std::size_t r = 0; r < sigma.size(); ++r)
        if (phase[r] == 3) sum += sigma[r], ++n;
      const double mean = sum / n;
      if (std::string(other) == axis)
        EXPECT_NEAR(periods_mean, mean, 0.01 * mean) << "sigma_" << other;
      else
        EXPECT_GT(std::abs(periods_mean - mean), 0.05 * mean) << "sigma_" << other;
    }
  }
}
