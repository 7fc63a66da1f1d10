// Figures: `vibrotriax plot` finds scripts/plot.py and a python3 with
// matplotlib and h5py, and renders non-trivial PNG and SVG files from a
// small run (with --novib) and from a small sweep.
#include <gtest/gtest.h>

#include <cstdlib>
#include <filesystem>
#include <string>
#include <vector>

#include "cli_test_support.hpp"

namespace {

using namespace vt_cli_test;

bool python_with_matplotlib() {
  return std::system("/usr/bin/python3 -c 'import matplotlib, h5py, numpy' >/dev/null 2>&1") == 0;
}

// A PNG starts with its 8-byte signature; an SVG is XML with an <svg>
// element. Both must hold more than an empty canvas.
void expect_figure(const std::string& figures, const std::string& name) {
  SCOPED_TRACE(name);
  const std::string png = read_file(figures + "/" + name + ".png");
  const std::string svg = read_file(figures + "/" + name + ".svg");
  ASSERT_GT(png.size(), 20000u) << "missing or near-empty " << name << ".png";
  EXPECT_EQ(png.substr(0, 8), std::string("\x89PNG\r\n\x1a\n", 8));
  ASSERT_GT(svg.size(), 20000u) << "missing or near-empty " << name << ".svg";
  EXPECT_TRUE(contains(svg, "<svg")) << svg.substr(0, 200);
  EXPECT_TRUE(contains(svg, "</svg>"));
}

TEST(PlotRun, StressStrainDilatancyAndVibrationWithTheCurveWithoutVibration) {
  ASSERT_TRUE(python_with_matplotlib())
      << "/usr/bin/python3 with matplotlib, h5py and numpy is needed (scripts/install-deps.sh)";
  const ScratchDir dir;
  const std::string run = dir.file("vib"), novib = dir.file("novib");
  ASSERT_EQ(run_cli(dir, {"run", kSmallConfig, "--out", run, "--quiet", "--threads", "1"}).code, 0);
  ASSERT_EQ(run_cli(dir, {"run", kSmallConfig, "--out", novib, "--quiet", "--threads", "1",
                          "--set", "vibration.enabled=false"})
                .code,
            0);
  const CliResult r = run_cli(dir, {"plot", run, "--novib", novib});
  ASSERT_EQ(r.code, 0) << r;
  for (const char* name : {"stress_strain", "dilatancy", "vibration_time", "micromechanics_time",
                           "energy_stages", "dynamic_response"})
    expect_figure(run + "/figures", name);
  EXPECT_TRUE(contains(r.out, run + "/figures/stress_strain.svg")) << r;
}

TEST(PlotSweep, DeltaPhiAgainstTheAmplitudeFromSweepH5) {
  ASSERT_TRUE(python_with_matplotlib())
      << "/usr/bin/python3 with matplotlib, h5py and numpy is needed (scripts/install-deps.sh)";
  const ScratchDir dir;
  const std::string sweep = dir.file("sweep.toml");
  write_file(sweep, "[sweep]\nbase = \"" + kSmallConfig +
                        "\"\nvary = \"amplitude\"\namplitudes = [0.3, 1.2]\nfrequency = 125.0\n");
  const std::string out = dir.file("out");
  const CliResult swept = run_cli(dir, {"sweep", sweep, "--out", out, "--jobs", "2"});
  ASSERT_EQ(swept.code, 0) << swept;
  const CliResult r = run_cli(dir, {"plot", out});
  ASSERT_EQ(r.code, 0) << r;
  // The sweep's base run is the curve without vibration.
  for (const char* name : {"delta_phi_vs_amplitude", "stress_strain", "dilatancy", "vibration_time"})
    expect_figure(out + "/figures", name);
}

TEST(PlotRun, ADirectoryWithoutResultsIsAnError) {
  ASSERT_TRUE(python_with_matplotlib())
      << "/usr/bin/python3 with matplotlib, h5py and numpy is needed (scripts/install-deps.sh)";
  const ScratchDir dir;
  const CliResult r = run_cli(dir, {"plot", dir.file("")});
  EXPECT_NE(r.code, 0) << r;
  EXPECT_TRUE(contains(r.err, "neither results.h5 nor sweep.h5")) << r;
}

}  // namespace
