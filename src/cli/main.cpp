// vibrotriax command line: one subcommand per file under src/cli/.
#include <string>
#include <vector>

#include <CLI/CLI.hpp>
#include <hdf5.h>

#include "base/wait_policy.hpp"
#include "checkpoint/checkpoint.hpp"
#include "cli/commands.hpp"

int main(int argc, char** argv) {
  // Before OpenMP starts a thread: libgomp reads its waiting policy once,
  // so this may execute the binary again with it set.
  vt::settle_wait_policy(argv);
  // Before any other HDF5 call. Every file is closed explicitly before main
  // returns; HDF5's exit handler would only close again a file whose close
  // failed (a full disk), and HDF5 1.10 crashes doing that (SIGSEGV in
  // H5F__close_cb from H5_term_library).
  H5dont_atexit();
  // Every checkpoint this process reads is parsed by a sandboxed child of
  // its own binary (checkpoint/checkpoint.hpp): a forged file cannot take
  // it down.
  vt::use_checkpoint_reader("/proc/self/exe");
  CLI::App app{"vibrotriax: DEM triaxial test of a granular specimen, sheared then vibrated"};
  app.require_subcommand(1);
  app.set_version_flag("--version", std::string(VIBROTRIAX_VERSION));

  const std::vector<vt::cli::Command> commands{
      vt::cli::add_run_command(app),
      vt::cli::add_resume_command(app),
      vt::cli::add_inspect_command(app),
      vt::cli::add_info_command(app),
      vt::cli::add_keys_command(app),
      vt::cli::add_bench_command(app),
      vt::cli::add_sweep_command(app),
      vt::cli::add_sweep_collect_command(app),
      vt::cli::add_plot_command(app),
      vt::cli::add_study_command(app),
      vt::cli::add_modes_command(app),
      vt::cli::add_read_checkpoint_command(app),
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
