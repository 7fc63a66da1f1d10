#include <memory>
#include <string>
#include <vector>

#include <CLI/CLI.hpp>
#include <fmt/format.h>

#include "checkpoint/checkpoint_store.hpp"
#include "cli/commands.hpp"
#include "cli/run_session.hpp"
#include "run/experiment.hpp"

namespace vt::cli {

namespace {

struct ResumeArgs {
  std::string dir;
  std::string from;
  SessionArgs session;
};

int resume(const ResumeArgs& args) {
  Checkpoint checkpoint;
  std::string path = args.from;
  // Said also when none is left: the reasons are the news then.
  std::vector<std::string> skipped;
  const auto say_skipped = [&] {
    for (const std::string& why : skipped) fmt::print(stderr, "skipping {}\n", why);
    skipped.clear();
  };
  try {
    if (path.empty()) path = CheckpointStore::newest_valid(args.dir, skipped);
    say_skipped();
    checkpoint = read_checkpoint(path);
  } catch (const std::exception& e) {
    say_skipped();
    fmt::print(stderr, "error: {}\n", e.what());
    return 2;
  }
  fmt::print("resuming {} from {} (step {}, {})\n", args.dir, path, checkpoint.sim.step,
             stage_name(checkpoint.protocol.stage));
  const double log_interval = checkpoint.config.output.log_interval;
  return run_session(args.session, args.dir, log_interval, [&](const RunOptions& options) {
    return resume_experiment(std::move(checkpoint), options);
  });
}

}  // namespace

Command add_resume_command(CLI::App& app) {
  auto args = std::make_shared<ResumeArgs>();
  CLI::App* cmd = app.add_subcommand(
      "resume", "Continue a run from its newest valid checkpoint; the outputs continue seamlessly");
  cmd->add_option("dir", args->dir, "The run's output directory")->required();
  cmd->add_option("--from", args->from, "Resume from this checkpoint instead of the newest");
  add_session_options(*cmd, args->session);
  return {cmd, [args] { return resume(*args); }};
}

}  // namespace vt::cli
