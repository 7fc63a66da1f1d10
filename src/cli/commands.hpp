// The subcommands of the CLI, one file each; each registers its options on
// the app and returns a handler to call once parsing succeeded.
// Exit codes: 0 success, 1 a run that failed (blow-up, no convergence, I/O),
// 2 bad input.
#pragma once

#include <functional>

namespace CLI {
class App;
}

namespace vt::cli {

// A registered subcommand and what to run when the user chose it.
struct Command {
  CLI::App* subcommand;
  std::function<int()> run;
};

Command add_run_command(CLI::App& app);
Command add_resume_command(CLI::App& app);
Command add_inspect_command(CLI::App& app);
Command add_info_command(CLI::App& app);
Command add_keys_command(CLI::App& app);
Command add_bench_command(CLI::App& app);
Command add_sweep_command(CLI::App& app);
Command add_sweep_collect_command(CLI::App& app);
Command add_plot_command(CLI::App& app);
Command add_study_command(CLI::App& app);
Command add_modes_command(CLI::App& app);
// Hidden: the sandboxed checkpoint reader's child.
Command add_read_checkpoint_command(CLI::App& app);

}  // namespace vt::cli
