#include <memory>
#include <string>

#include <CLI/CLI.hpp>
#include <fmt/format.h>

#include "checkpoint/checkpoint.hpp"
#include "cli/commands.hpp"

namespace vt::cli {

namespace {

int inspect(const std::string& path) {
  try {
    const CheckpointInfo info = inspect_checkpoint(path);
    fmt::print("checkpoint     {}\n", path);
    fmt::print("format         {} (written by vibrotriax {})\n", info.format_version,
               info.code_version);
    fmt::print("stage          {}\n", info.stage);
    fmt::print("step           {}\n", info.step);
    fmt::print("time           {:.6f} s\n", info.time);
    fmt::print("particles      {}\n", info.particles);
    fmt::print("contacts       {} touching pairs ({} pair slots, {} wall slots)\n",
               info.contacts, info.pair_slots, info.wall_slots);
    fmt::print("config hash    {}\n", info.config_hash);
    fmt::print("checksum       {} (verified)\n", info.checksum);
    fmt::print("size           {:.1f} MiB\n", static_cast<double>(info.file_bytes) / (1 << 20));
    return 0;
  } catch (const std::exception& e) {
    fmt::print(stderr, "error: {}\n", e.what());
    return 2;
  }
}

}  // namespace

Command add_inspect_command(CLI::App& app) {
  auto path = std::make_shared<std::string>();
  CLI::App* cmd = app.add_subcommand("inspect", "Print what a checkpoint holds, after verifying it");
  cmd->add_option("file", *path, "Checkpoint file (.h5)")->required();
  return {cmd, [path] { return inspect(*path); }};
}

}  // namespace vt::cli
