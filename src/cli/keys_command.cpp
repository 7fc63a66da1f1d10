// `vibrotriax keys`: every config key with its default, unit and meaning;
// with --markdown, the table of docs/configuration.md.
#include <memory>

#include <CLI/CLI.hpp>
#include <fmt/format.h>

#include "cli/commands.hpp"
#include "config/config.hpp"

namespace vt::cli {

Command add_keys_command(CLI::App& app) {
  CLI::App* cmd =
      app.add_subcommand("keys", "List every config key with its default, unit and meaning");
  auto markdown = std::make_shared<bool>(false);
  cmd->add_flag("--markdown", *markdown, "as the Markdown table of docs/configuration.md");
  return {cmd, [markdown] {
            fmt::print("{}", *markdown ? keys_markdown() : describe(Config{}));
            return 0;
          }};
}

}  // namespace vt::cli
