#include <filesystem>
#include <memory>
#include <string>

#include <CLI/CLI.hpp>
#include <fmt/format.h>

#include "cli/commands.hpp"
#include "cli/run_session.hpp"
#include "run/modes.hpp"

namespace vt::cli {

namespace fs = std::filesystem;

namespace {

struct ModesArgs {
  std::string source;            // a run directory or a checkpoint file
  std::string at = "point-A";    // the state of a run directory
  std::string out_dir;           // default: SOURCE/modes-<at>
  ModesRequest request;
  SessionArgs session;
};

int modes(ModesArgs args) {
  std::string checkpoint_path = args.source;
  if (!fs::exists(args.source)) {
    fmt::print(stderr, "error: {}: no such run directory or checkpoint file\n", args.source);
    return 2;
  }
  if (fs::is_directory(args.source)) {
    checkpoint_path = (fs::path(args.source) / "checkpoints" / (args.at + ".h5")).string();
    if (args.out_dir.empty())
      args.out_dir = (fs::path(args.source) / ("modes-" + args.at)).string();
  } else if (args.out_dir.empty()) {
    fmt::print(stderr, "error: modes of a checkpoint file needs --out DIR\n");
    return 2;
  }
  Checkpoint checkpoint;
  try {
    checkpoint = read_checkpoint(checkpoint_path);
  } catch (const std::exception& e) {
    fmt::print(stderr, "error: {}\n", e.what());
    return 2;
  }
  std::error_code ec;
  fs::remove_all(fs::path(args.out_dir) / "checkpoints", ec);
  fs::create_directories(args.out_dir, ec);
  ModesResult result;
  const int code = run_session(
      args.session, args.out_dir, checkpoint.config.output.log_interval,
      [&](const RunOptions& options) {
        result = measure_modes(checkpoint, args.request, options);
        return RunSummary{};
      },
      [&] {
        if (!result.mode.rang())
          return fmt::format(
              "no first axial mode at {} ({} walls): the response to the pulse does not ring "
              "(damping ratio {:.2f} at {:.1f} Hz, {:.1f} cycles recorded): overdamped, or no "
              "mode in the record\nresults: {}/modes.json\n",
              result.state, result.axis, result.mode.damping_ratio, result.mode.frequency,
              result.mode.cycles, args.out_dir);
        return fmt::format(
            "first axial mode at {} ({} walls): f_1 = {:.1f} Hz, damping ratio {:.3f} ({:.1f} "
            "cycles recorded, pulse at {:.0f} Hz)\nresults: {}/modes.json\n",
            result.state, result.axis, result.mode.frequency, result.mode.damping_ratio,
            result.mode.cycles, result.pulse_frequency, args.out_dir);
      });
  // A measurement that found no mode failed, though its runs did not.
  return code == 0 && !result.mode.rang() ? 1 : code;
}

}  // namespace

Command add_modes_command(CLI::App& app) {
  auto args = std::make_shared<ModesArgs>();
  CLI::App* cmd = app.add_subcommand(
      "modes", "Measure the packing's first axial mode and its damping: a pulse of the "
               "vibrated walls at a saved state, and the ring-down of their stress");
  cmd->add_option("source", args->source,
                  "A run directory (its checkpoints/<--at>.h5) or a checkpoint file")
      ->required();
  cmd->add_option("--at", args->at, "The state of a run directory")
      ->check(CLI::IsMember({"point-A", "end-compaction"}))
      ->capture_default_str();
  cmd->add_option("--out", args->out_dir, "Output directory (default: SOURCE/modes-<at>)");
  cmd->add_option("--strain", args->request.strain, "The pulse's strain amplitude")
      ->check(CLI::PositiveNumber)
      ->capture_default_str();
  cmd->add_option("--pulse-frequency", args->request.pulse_frequency,
                  "Hz: the pulse is one period of the strain-rate law at this frequency; 0: "
                  "twice the mode's, found by a first pulse at 2 kHz")
      ->check(CLI::NonNegativeNumber)
      ->capture_default_str();
  cmd->add_option("--duration", args->request.duration, "s of ring-down recorded")
      ->check(CLI::PositiveNumber)
      ->capture_default_str();
  add_session_options(*cmd, args->session);
  return {cmd, [args] { return modes(*args); }};
}

}  // namespace vt::cli
