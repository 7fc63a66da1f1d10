// `vibrotriax study [STUDY.toml] --out DIR`: every sweep of a study at once
// (one pool of cases, the bases shared where the sweeps make the same), each
// collected, then DIR/study.json and, by scripts/study_report.py, every
// figure into DIR/figures and DIR/report.md. Run again to continue.
#include <sys/wait.h>
#include <unistd.h>

#include <cerrno>
#include <csignal>
#include <cstring>
#include <filesystem>
#include <memory>
#include <string>
#include <vector>

#include <CLI/CLI.hpp>
#include <fmt/format.h>

#include "base/progress.hpp"
#include "cli/commands.hpp"
#include "cli/python_scripts.hpp"
#include "cli/run_session.hpp"
#include "cli/sweep_scheduler.hpp"
#include "io/atomic_file.hpp"
#include "io/json.hpp"
#include "run/modes.hpp"
#include "study/study.hpp"
#include "study/sweep_collect.hpp"
#include "study/sweep_layout.hpp"
#include "study/sweep_run.hpp"

namespace vt::cli {

namespace fs = std::filesystem;

namespace {

struct StudyArgs {
  std::string file;
  std::string out;
  bool list = false;
  int jobs = 0;
  SessionArgs session;
};

void write_study_json(const Study& study, const std::string& out, const ScheduleOutcome& outcome,
                      int jobs) {
  Json sweeps = Json::array();
  for (const StudySweep& s : study.sweeps)
    sweeps.push_back({{"name", s.name}, {"dir", s.name}, {"title", s.title}, {"file", s.source}});
  const ReferencePair reference = reference_pair(study);
  Json pair = Json::object();
  if (!reference.vibrated.empty()) pair["vibrated"] = reference.vibrated;
  if (!reference.novib.empty()) pair["novib"] = reference.novib;
  // The wall time of every session that ran cases of this study.
  const std::string path = (fs::path(out) / "study.json").string();
  double wall_seconds = outcome.seconds;
  try {
    if (fs::exists(path)) wall_seconds += number_at(read_json_file(path), {"wall_seconds"});
  } catch (const JsonError&) {
    // a torn or foreign file: this session's time alone
  }
  const Json study_json = {{"title", study.title},   {"config", study.path},
                           {"sweeps", sweeps},       {"reference", pair},
                           {"seeds", study.sweeps.front().sweep.seeds},
                           {"wall_seconds", wall_seconds},
                           {"jobs", jobs}};
  write_file_atomically(path, study_json.dump(2) + "\n");
}

// scripts/study_report.py DIR, its output on ours; its exit code.
int draw_report(const std::string& out) {
  const std::string script = find_script("study_report.py");
  const std::string python = find_python();
  if (script.empty() || python.empty()) {
    fmt::print(stderr, "error: the figures and report.md were not made: {}; then run `{} {}`\n",
               script.empty() ? "cannot find scripts/study_report.py next to this binary or in its "
                                "source tree (set VIBROTRIAX_SCRIPTS_DIR)"
                              : python_missing_message(),
               script.empty() ? "scripts/study_report.py" : script, out);
    return 1;
  }
  std::fflush(stdout);
  const pid_t pid = ::fork();
  if (pid == 0) {
    std::vector<std::string> text = {python, script, out};
    std::vector<char*> argv;
    for (std::string& a : text) argv.push_back(a.data());
    argv.push_back(nullptr);
    ::execvp(argv[0], argv.data());
    std::_Exit(127);
  }
  int status = 0;
  if (pid < 0 || ::waitpid(pid, &status, 0) != pid) {
    fmt::print(stderr, "error: cannot run {}: {}\n", script, std::strerror(errno));
    return 1;
  }
  return WIFEXITED(status) ? WEXITSTATUS(status) : 128 + WTERMSIG(status);
}

// `--list`: each sweep's cases and the state they fork from.
void list_study(const Study& study) {
  for (const StudySweep& s : study.sweeps)
    fmt::print("{:<12} {:<40} {} cases, forked from {}\n", s.name, s.source,
               s.sweep.points() * (study.seeds.empty() ? s.sweep.seeds.size() : study.seeds.size()),
               s.sweep.fork_text());
}

// Each sweep's cases, run in DIR/<sweep> from the sweep file written there.
std::vector<SweepTask> sweep_tasks(const Study& study, const std::string& out) {
  std::vector<SweepTask> tasks;
  tasks.reserve(study.sweeps.size());
  for (const StudySweep& s : study.sweeps)
    tasks.push_back({&s.sweep, (fs::path(out) / s.name / "sweep.toml").string(),
                     (fs::path(out) / s.name).string()});
  return tasks;
}

CaseSchedule schedule_of(const StudyArgs& args) {
  CaseSchedule schedule;
  schedule.threads = args.session.threads > 0 ? args.session.threads : 1;
  schedule.jobs = args.jobs > 0 ? args.jobs : default_jobs(schedule.threads);
  schedule.checkpoint_every = args.session.checkpoint_every;
  schedule.keep = args.session.keep;
  return schedule;
}

void print_plan(const Study& study, const std::string& file, const CaseSchedule& schedule) {
  std::size_t cases = 0;
  for (const StudySweep& s : study.sweeps) cases += s.sweep.cases.size();
  fmt::print("study {} ({}): {} sweeps, {} cases; {} job{} x {} thread{}\n", study.title, file,
             study.sweeps.size(), cases, schedule.jobs, schedule.jobs == 1 ? "" : "s",
             schedule.threads, schedule.threads == 1 ? "" : "s");
  for (const StudySweep& s : study.sweeps)
    fmt::print("  {:<12} {} cases ({} points x {} seeds), forked from {}\n", s.name,
               s.sweep.cases.size(), s.sweep.points(), s.sweep.seeds.size(),
               s.sweep.fork_text());
  std::fflush(stdout);
}

// The first axial mode of each base at point A that has none yet (a base
// two sweeps share is measured once), in BASE/modes-point-A: what the
// sweeps' f_v / f_1 column reads.
void measure_base_modes(const std::vector<SweepTask>& tasks, int threads) {
  for (const SweepTask& task : tasks) {
    if (task.sweep->fork_point != ProtocolPoint::PointA) continue;
    for (const std::int64_t seed : task.sweep->seeds) {
      const fs::path base = sweep_base_dir(task.out, seed);
      const fs::path out = base / "modes-point-A";
      if (!fs::exists(base / "checkpoints" / "point-A.h5") || fs::exists(out / "modes.json"))
        continue;
      const Checkpoint state = read_checkpoint((base / "checkpoints" / "point-A.h5").string());
      if (state.config.cell.boundary == Boundary::periodic) continue;  // no wave between walls
      RunOptions options;
      options.out_dir = out.string();
      options.threads = {threads, false, "--threads"};
      fs::create_directories(out);
      const ModesResult r = measure_modes(state, ModesRequest{}, options);
      if (r.mode.rang())
        fmt::print("first axial mode of {}: f_1 = {:.1f} Hz, damping ratio {:.3f}\n",
                   base.string(), r.mode.frequency, r.mode.damping_ratio);
      else
        fmt::print("no first axial mode of {}: its response to the pulse does not ring\n",
                   base.string());
    }
  }
}

// Collects every sweep, naming each case still missing, and writes
// study.json; returns how many are missing.
std::size_t collect_study(const Study& study, const std::vector<SweepTask>& tasks,
                          const std::string& out, const ScheduleOutcome& outcome, int jobs) {
  std::size_t missing = 0;
  for (const SweepTask& task : tasks) {
    const SweepCollection collection = collect_sweep(task.out);
    for (const std::string& m : collection.missing)
      fmt::print(stderr, "missing: {}: {}\n", fs::path(task.out).filename().string(), m);
    missing += collection.missing.size();
  }
  write_study_json(study, out, outcome, jobs);
  return missing;
}

int study_command(const StudyArgs& args) {
  Study study;
  std::vector<SweepTask> tasks;
  try {
    study = load_study(args.file);
    if (args.list) {
      list_study(study);
      return 0;
    }
    if (args.out.empty()) {
      fmt::print(stderr, "error: study needs --out DIR (or --list)\n");
      return 2;
    }
    prepare_study(study, args.out);
    tasks = sweep_tasks(study, args.out);
  } catch (const ConfigError& e) {
    fmt::print(stderr, "error: {}\n", e.what());
    return 2;
  }
  const CaseSchedule schedule = schedule_of(args);
  print_plan(study, args.file, schedule);
  ScheduleOutcome outcome;
  std::size_t missing = 0;
  try {
    outcome = run_cases(tasks, schedule);
    if (outcome.stopped_by == 0) measure_base_modes(tasks, schedule.threads);
    missing = collect_study(study, tasks, args.out, outcome, schedule.jobs);
  } catch (const ConfigError& e) {
    fmt::print(stderr, "error: {}\n", e.what());
    return 2;
  } catch (const std::exception& e) {
    fmt::print(stderr, "error: {}\n", e.what());
    return 1;
  }
  if (outcome.stopped_by != 0) {
    fmt::print(stderr, "stopped by {}: run the same command again to continue\n",
               outcome.stopped_by == SIGINT ? "SIGINT" : "SIGTERM");
    return 128 + outcome.stopped_by;
  }
  fmt::print("cases done in {} ({} run, {} already completed)\n", format_duration(outcome.seconds),
             outcome.to_run, outcome.done_before);
  const int report = draw_report(args.out);
  if (report == 0)
    fmt::print("study done: {}/report.md, figures in {}/figures\n", args.out, args.out);
  return outcome.failed == 0 && missing == 0 && report == 0 ? 0 : 1;
}

}  // namespace

Command add_study_command(CLI::App& app) {
  auto args = std::make_shared<StudyArgs>();
  args->file = find_project_file("configs/study.toml");
  CLI::App* cmd = app.add_subcommand(
      "study", "Run a study's sweeps as one (bases shared), then its figures and report.md");
  cmd->add_option("study", args->file, "Study file (default: configs/study.toml)")
      ->capture_default_str();
  cmd->add_option("--out", args->out, "Study directory (created if missing)");
  cmd->add_flag("--list", args->list, "Print the sweeps and their cases; run nothing");
  cmd->add_option("--jobs", args->jobs, "Cases run at once (default: cores / threads)")
      ->check(CLI::PositiveNumber);
  add_session_options(*cmd, args->session);
  return {cmd, [args] { return study_command(*args); }};
}

}  // namespace vt::cli
