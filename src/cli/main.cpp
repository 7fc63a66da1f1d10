// vibrotriax command line: one subcommand per file under src/cli/.
#include <string>
#include <vector>

#include <CLI/CLI.hpp>

#include "cli/commands.hpp"

int main(int argc, char** argv) {
  CLI::App app{"vibrotriax: DEM triaxial test of a granular sample, sheared then vibrated"};
  app.require_subcommand(1);
  app.set_version_flag("--version", std::string(VIBROTRIAX_VERSION));

  const std::vector<vt::cli::Command> commands{
      vt::cli::add_run_command(app),
      vt::cli::add_resume_command(app),
      vt::cli::add_inspect_command(app),
      vt::cli::add_info_command(app),
      vt::cli::add_bench_command(app),
      vt::cli::add_sweep_command(app),
      vt::cli::add_sweep_collect_command(app),
      vt::cli::add_plot_command(app),
  };
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    return app.exit(e) == 0 ? 0 : 2;
  }
  for (const vt::cli::Command& command : commands)
    if (*command.subcommand) return command.run();
  return 2;
}
