#include <H5public.h>
#include <Eigen/Core>
#include <fmt/format.h>
#include <omp.h>
#include <toml++/toml.h>
#include <CLI/CLI.hpp>

#include "base/thread_budget.hpp"
#include "base/wait_policy.hpp"
#include "cli/commands.hpp"

namespace vt::cli {

namespace {

int info() {
  fmt::print("vibrotriax {}\n", VIBROTRIAX_VERSION);
  fmt::print("build type     {}\n", VIBROTRIAX_BUILD_TYPE);
  fmt::print("compiler       {}\n", __VERSION__);
#if defined(__AVX512F__)
  const char* simd = "AVX-512 (8 doubles)";
#elif defined(__AVX2__)
  const char* simd = "AVX2 (4 doubles)";
#elif defined(__SSE2__)
  const char* simd = "SSE2 (2 doubles)";
#else
  const char* simd = "none";
#endif
  fmt::print("SIMD width     {}\n", simd);
  fmt::print("OpenMP         {}\n", _OPENMP);
  const ThreadBudget budget = thread_budget();
  fmt::print("threads        {} ({})\n", budget.threads, budget.source);
  fmt::print("waiting        {}\n", wait_policy_description());
  fmt::print("Eigen          {}.{}.{}\n", EIGEN_WORLD_VERSION, EIGEN_MAJOR_VERSION,
             EIGEN_MINOR_VERSION);
  fmt::print("HDF5           {}.{}.{}\n", H5_VERS_MAJOR, H5_VERS_MINOR, H5_VERS_RELEASE);
  fmt::print("fmt            {}\n", FMT_VERSION);
  fmt::print("toml++         {}.{}.{}\n", TOML_LIB_MAJOR, TOML_LIB_MINOR, TOML_LIB_PATCH);
  fmt::print("CLI11          {}\n", CLI11_VERSION);
  return 0;
}

}  // namespace

Command add_info_command(CLI::App& app) {
  CLI::App* cmd = app.add_subcommand("info", "Print version, build and dependency information");
  return {cmd, info};
}

}  // namespace vt::cli
