// The hidden `__read-checkpoint` command: the sandboxed checkpoint reader's
// child (src/checkpoint/checkpoint_sandbox.hpp), which the library starts as
// /proc/self/exe. Not for people: it writes a binary stream to stdout.
#include <cstdint>
#include <cstdlib>
#include <filesystem>
#include <memory>
#include <string>

#include <CLI/CLI.hpp>

#include "checkpoint/checkpoint_sandbox.hpp"
#include "cli/commands.hpp"

namespace vt::cli {

namespace {

struct ReadArgs {
  std::string path;
  std::int64_t seconds = 0;
  std::int64_t memory_bytes = 0;
};

[[noreturn]] void read_checkpoint_child(const ReadArgs& args) {
  // Run by hand, the limits the parent would set.
  std::error_code ec;
  const auto bytes = std::filesystem::file_size(args.path, ec);
  ReaderLimits limits = reader_limits(ec ? 0 : static_cast<std::int64_t>(bytes));
  if (args.seconds > 0) limits.seconds = args.seconds;
  if (args.memory_bytes > 0) limits.memory_bytes = args.memory_bytes;
  // No exit handlers: nothing to clean up, and they may need system calls
  // that the sandbox forbids.
  std::_Exit(serve_checkpoint_read(args.path, limits));
}

}  // namespace

Command add_read_checkpoint_command(CLI::App& app) {
  auto args = std::make_shared<ReadArgs>();
  CLI::App* cmd = app.add_subcommand(kReadCheckpointCommand, "");
  cmd->group("");  // hidden from --help
  cmd->add_option("file", args->path)->required();
  cmd->add_option("--seconds", args->seconds);
  cmd->add_option("--memory-bytes", args->memory_bytes);
  return {cmd, [args]() -> int { read_checkpoint_child(*args); }};
}

}  // namespace vt::cli
