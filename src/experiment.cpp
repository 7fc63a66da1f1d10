#include "vibrotriax/experiment.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <limits>
#include <filesystem>
#include <memory>
#include <numbers>

#include <fmt/format.h>
#include <omp.h>

#include "vibrotriax/checkpoint_store.hpp"
#include "vibrotriax/diagnostics.hpp"
#include "vibrotriax/integrator.hpp"
#include "vibrotriax/packing.hpp"
#include "vibrotriax/protocol.hpp"
#include "vibrotriax/series_record.hpp"
#include "vibrotriax/snapshot_file.hpp"
#include "vibrotriax/stop_signal.hpp"

namespace vt {

namespace fs = std::filesystem;

namespace {

double degrees(double radians) { return radians * 180.0 / std::numbers::pi; }

}  // namespace

std::int64_t sample_interval(const Config& c, double dt) {
  if (c.output.sample_every > 0) return c.output.sample_every;
  return std::max<std::int64_t>(1, std::llround(1.0 / (20.0 * c.vibration.frequency * dt)));
}

double RunSummary::particle_steps_per_second() const {
  return wall_seconds > 0 ? static_cast<double>(particles) * static_cast<double>(total_steps) /
                                wall_seconds
                          : 0.0;
}

JsonObject RunSummary::to_json() const {
  JsonObject stages_json;
  for (const StageRecord& s : stages)
    stages_json.add(s.name, JsonObject()
                                .add("steps", s.steps)
                                .add("sim_seconds", s.sim_seconds)
                                .add("wall_seconds", s.wall_seconds));
  JsonObject j;
  j.add("status", status);
  if (!error.empty()) j.add("error", error);
  j.add("code_version", VIBROTRIAX_VERSION)
      .add("particles", particles)
      .add("dt", dt)
      .add("threads", threads)
      .add("vibration", vibration)
      .add("phi_A_deg", phi_a_deg)
      .add("phi_B_deg", phi_b_deg)
      .add("delta_phi_deg", delta_phi_deg)
      .add("sigma_z_A", sigma_z_a)
      .add("sigma_z_B", sigma_z_b)
      .add("eps_z_A", eps_z_a)
      .add("eps_v_A", eps_v_a)
      .add("eps_v_B", eps_v_b)
      .add("delta_eps_v", eps_v_b - eps_v_a)
      .add("compaction_stress_error", compaction_stress_error)
      .add("compaction_unbalanced_force", compaction_unbalanced)
      .add("lateral_stress_mean_shear", lateral_stress_shear)
      .add("lateral_stress_mean_final", lateral_stress_final)
      .add("stages", stages_json)
      .add("total_steps", total_steps)
      .add("wall_seconds", wall_seconds)
      .add("particle_steps_per_second", particle_steps_per_second())
      .add("neighbor_builds", neighbor_builds);
  JsonObject profile;
  for (const auto& [name, seconds] : times.named()) profile.add(name, seconds);
  j.add("profile_seconds", profile)
      .add("parallel_regions_per_step", times.parallel_regions_per_step())
      .add("barriers_per_step", times.barriers_per_step())
      .add("serial_fraction", times.serial_fraction());
  return j;
}

std::string RunSummary::profile_text() const {
  const double total = times.total();
  std::string s = fmt::format("  time per stage of the step (this session, {} steps):\n", session_steps);
  for (const auto& [name, seconds] : times.named())
    s += fmt::format("    {:<16} {:>8.3f} s  {:5.1f} %  {:8.1f} ns/particle-step\n", name, seconds,
                     total > 0 ? 100.0 * seconds / total : 0.0,
                     session_steps > 0 ? 1e9 * seconds / (static_cast<double>(session_steps) *
                                                           static_cast<double>(particles))
                                       : 0.0);
  s += fmt::format("    {:.2f} parallel regions and {:.2f} barriers per step, {:.2f} % of the time "
                   "in single-thread sections\n",
                   times.parallel_regions_per_step(), times.barriers_per_step(),
                   100.0 * times.serial_fraction());
  return s;
}

std::string RunSummary::to_text() const {
  std::string s;
  s += fmt::format("{} particles, dt = {:.4g} s, {} thread{}\n", particles, dt, threads,
                   threads == 1 ? "" : "s");
  for (const StageRecord& st : stages)
    s += fmt::format("  {:<12} {:>9} steps  {:>8.4f} s simulated  {:>8.2f} s wall\n", st.name,
                     st.steps, st.sim_seconds, st.wall_seconds);
  s += fmt::format("  compaction: stress error {:.2e}, unbalanced force {:.2e}\n",
                   compaction_stress_error, compaction_unbalanced);
  s += fmt::format("  point A: sigma_z = {:.1f} Pa  phi_A = {:.3f} deg  eps_v = {:.5f}\n",
                   sigma_z_a, phi_a_deg, eps_v_a);
  s += fmt::format("  point B: sigma_z = {:.1f} Pa  phi_B = {:.3f} deg  eps_v = {:.5f} ({})\n",
                   sigma_z_b, phi_b_deg, eps_v_b,
                   vibration ? "windowed mean after vibration" : "windowed mean, no vibration");
  s += fmt::format("  delta_phi = {:+.3f} deg   delta eps_v = {:+.5f}\n", delta_phi_deg,
                   eps_v_b - eps_v_a);
  s += fmt::format("  lateral stress (time mean): shear {:.1f} Pa, final stage {:.1f} Pa\n",
                   lateral_stress_shear, lateral_stress_final);
  s += fmt::format("  {} steps in {:.2f} s: {:.3g} particle-steps/s\n", total_steps, wall_seconds,
                   particle_steps_per_second());
  return s;
}

Interrupted::Interrupted(int sig, const std::string& path)
    : std::runtime_error(fmt::format("stopped by signal {} after writing {}", sig, path)),
      signal(sig),
      checkpoint(path) {}

void check_fork_config(const Config& saved, const Config& wanted, const ProtocolState& state) {
  const bool in_compaction = state.phase == Phase::Compaction;
  const bool before_final_stage =
      in_compaction || (state.phase == Phase::Shear && !state.past_point_a);
  auto may_change = [&](const std::string& key) {
    if (key.starts_with("output.")) return true;
    if (key.starts_with("vibration.")) return before_final_stage;
    if (key.starts_with("shear.") || key == "particles.friction" ||
        key == "compaction.stress_tolerance" || key == "compaction.unbalanced_tolerance" ||
        key == "compaction.max_time")
      return in_compaction;
    return false;
  };
  const auto before = key_values(saved);
  const auto after = key_values(wanted);
  for (std::size_t k = 0; k < before.size(); ++k)
    if (before[k].second != after[k].second && !may_change(before[k].first))
      throw ConfigError(fmt::format(
          "{} = {} differs from the checkpoint's {} = {}, and it cannot change after the state "
          "was saved ({}{}); only {} may",
          before[k].first, after[k].second, before[k].first, before[k].second,
          phase_name(state.phase), state.past_point_a ? ", past point A" : "",
          in_compaction ? "shear.*, vibration.*, output.*, particles.friction and the "
                          "compaction tolerances"
          : before_final_stage ? "vibration.* and output.*"
                               : "output.*"));
}

namespace {

using Clock = std::chrono::steady_clock;

double seconds_since(Clock::time_point start) {
  return std::chrono::duration<double>(Clock::now() - start).count();
}

std::string stage_label(const ProtocolState& st, const Config& config) {
  if (st.next_stage_pending) {
    if (st.phase == Phase::Compaction) return "shear";
    return config.vibration.enabled ? "vibration" : "shear past A";
  }
  if (st.past_point_a) return "shear past A";
  return phase_name(st.phase);
}

// The named checkpoint written when a stage ends.
std::string stage_checkpoint_name(const std::string& stage) {
  if (stage == "compaction") return "end-compaction";
  if (stage == "shear") return "point-A";
  return "final";
}

// The fault a test asks for: particle `id` goes NaN (position and
// velocity), as if its own update had failed in the last step.
void inject_nan(Simulation& sim, std::int64_t id) {
  constexpr double nan = std::numeric_limits<double>::quiet_NaN();
  for (std::size_t i = 0; i < sim.particles.size(); ++i)
    if (sim.particles.id[i] == id) sim.particles.x[i] = sim.particles.vx[i] = nan;
}

// A fault that a test asks for must happen: an unknown particle id or a
// step already behind the run would silently test nothing.
void check_injection(const Simulation& sim, const RunOptions& options) {
  if (options.inject_nan_step < 0) return;
  const auto& ids = sim.particles.id;
  if (std::find(ids.begin(), ids.end(), options.inject_nan_particle) == ids.end())
    throw ConfigError(fmt::format("--inject-nan {}:{}: no particle has id {} (the ids are 0 to {})",
                                  options.inject_nan_step, options.inject_nan_particle,
                                  options.inject_nan_particle, sim.particles.size() - 1));
  if (options.inject_nan_step <= sim.step)
    throw ConfigError(fmt::format("--inject-nan {}:{}: step {} is not after the run's start (step {})",
                                  options.inject_nan_step, options.inject_nan_particle,
                                  options.inject_nan_step, sim.step));
}

enum class Series { Create, Continue };

// The run loop shared by fresh, resumed and forked runs.
RunSummary execute(const Config& config, Simulation& sim, Protocol& protocol, RunRecord record,
                   Series series_start, const RunOptions& options) {
  const auto session_start = Clock::now();
  const std::int64_t first_step = sim.step;
  const double pressure = config.compaction.pressure;
  const std::int64_t every = sample_interval(config, sim.dt);
  const fs::path out(options.out_dir);
  const bool writes_files = !options.out_dir.empty();
  check_injection(sim, options);  // before any file is written

  RunSummary summary;
  summary.particles = static_cast<std::int64_t>(sim.particles.size());
  summary.dt = sim.dt;
  summary.threads = omp_get_max_threads();
  summary.vibration = config.vibration.enabled;

  std::unique_ptr<SeriesFile> series;
  std::unique_ptr<CheckpointStore> store;
  if (writes_files) {
    const std::string path = (out / "results.h5").string();
    if (series_start == Series::Create)
      series = std::make_unique<SeriesFile>(
          path, series_columns(),
          std::vector<std::pair<std::string, std::string>>{
              {"config", to_toml(config)}, {"code_version", VIBROTRIAX_VERSION}});
    else
      series = std::make_unique<SeriesFile>(SeriesFile::Reopen{}, path, series_columns(),
                                            record.series_rows);
    store = std::make_unique<CheckpointStore>(options.out_dir, options.keep_checkpoints);
  }
  std::unique_ptr<SnapshotFile> snapshots;
  const Config::Output& output = config.output;
  if (writes_files && (output.snapshot_every > 0 || output.snapshot_stage_ends)) {
    const std::string path = (out / "snapshots.h5").string();
    if (series_start == Series::Create || !fs::exists(path))
      snapshots = std::make_unique<SnapshotFile>(path, output.snapshot_contacts);
    else
      snapshots = std::make_unique<SnapshotFile>(SnapshotFile::Reopen{}, path,
                                                 output.snapshot_contacts, sim.step);
  }
  // A frame on every snapshot step and, if asked, at the start and each stage end.
  auto snapshot = [&](bool stage_boundary) {
    const bool due = (output.snapshot_every > 0 && sim.step % output.snapshot_every == 0) ||
                     (stage_boundary && output.snapshot_stage_ends);
    if (!snapshots || !due) return;
    const auto t = Clock::now();
    snapshots->write(sim);
    sim.times.output += seconds_since(t);
  };
  auto record_sample = [&] {
    if (series)
      series->append(series_row(sim, protocol.state.phase,
                                measure(sim, protocol.state.reference_length, pressure)));
  };
  auto write_summary = [&] {
    if (writes_files)
      write_file_atomically((out / "summary.json").string(), summary.to_json().dump() + "\n");
  };

  auto stage_start = Clock::now();
  // The record as it stands now, for a checkpoint.
  auto current_record = [&] {
    RunRecord r = record;
    r.series_rows = series ? series->rows_written() : 0;
    r.stage_wall_seconds += seconds_since(stage_start);
    r.wall_seconds += seconds_since(session_start);
    return r;
  };
  auto save = [&](const std::string& name) {
    if (!store) return std::string();
    const auto t = Clock::now();
    series->flush();  // the checkpoint's samples must be on disk first
    std::string path = name.empty()
                           ? store->save_periodic(config, sim, protocol.state, current_record())
                           : store->save_named(name, config, sim, protocol.state, current_record());
    sim.times.output += seconds_since(t);
    return path;
  };
  CheckpointClock checkpoint_clock(options.checkpoints, sim.step, sim.dt);

  if (options.progress) options.progress->begin(stage_label(protocol.state, config));
  try {
    if (series_start == Series::Create) {
      record_sample();
      snapshot(true);
    }
    while (!protocol.finished()) {
      const std::string label = stage_label(protocol.state, config);
      const bool stage_ended = protocol.advance();
      if (sim.step == options.inject_nan_step) inject_nan(sim, options.inject_nan_particle);
      if (stage_ended || sim.step % every == 0) {
        const auto t = Clock::now();
        record_sample();
        sim.times.output += seconds_since(t);
      }
      snapshot(stage_ended);
      if (options.progress && (sim.step & 63) == 0) {
        const std::string detail =
            protocol.state.phase == Phase::Compaction
                ? fmt::format("stress error {:.2e}", protocol.last_stress_error())
                : fmt::format("eps_z {:+.5f}  sigma_z {:.0f} Pa",
                              std::log(sim.cell.length(2) / protocol.state.reference_length[2]),
                              sim.cell.stress(2));
        options.progress->update(protocol.progress(), detail);
      }
      if (stage_ended) {
        const std::int64_t steps = sim.step - record.stage_first_step;
        record.stages.push_back({label, steps, static_cast<double>(steps) * sim.dt,
                                 record.stage_wall_seconds + seconds_since(stage_start)});
        record.stage_first_step = sim.step;
        record.stage_wall_seconds = 0.0;
        stage_start = Clock::now();
        if (options.progress) {
          options.progress->end(fmt::format("{} steps", steps));
          if (!protocol.finished()) options.progress->begin(stage_label(protocol.state, config));
        }
        save(stage_checkpoint_name(label));
        checkpoint_clock.written(sim.step, seconds_since(session_start));
      } else if (checkpoint_clock.due(sim.step, seconds_since(session_start))) {
        save("");
        checkpoint_clock.written(sim.step, seconds_since(session_start));
      }
      if (const int sig = stop_signal(); sig != 0) {
        const std::string path = save("");
        throw Interrupted(sig, path);
      }
    }
  } catch (const Interrupted&) {
    if (series) series->flush();
    throw;
  } catch (const std::exception& e) {
    summary.status = "failed";
    summary.error = e.what();
    summary.total_steps = sim.step;
    summary.stages = record.stages;
    summary.wall_seconds = record.wall_seconds + seconds_since(session_start);
    // The failure may be the series itself (disk full): still try to say so
    // in summary.json, and report the original error. If the series had not
    // failed before, its failure here is news, and is said once, here.
    const bool series_had_failed = series && series->flush_failed();
    try {
      if (series) series->flush();
    } catch (const std::exception& flush_error) {
      if (!series_had_failed) fmt::print(stderr, "vibrotriax: {}\n", flush_error.what());
    }
    write_summary();
    throw;
  }

  const ProtocolState& st = protocol.state;
  summary.stages = record.stages;
  summary.compaction_stress_error = st.compaction_stress_error;
  summary.compaction_unbalanced = st.compaction_unbalanced;
  summary.sigma_z_a = st.sigma_z_a;
  summary.eps_z_a = st.eps_z_a;
  summary.eps_v_a = st.eps_v_a;
  summary.sigma_z_b =
      st.window_sum / static_cast<double>(std::max<std::int64_t>(1, st.window_steps));
  summary.eps_v_b = measure(sim, st.reference_length, pressure).volumetric_strain;
  summary.phi_a_deg = degrees(friction_angle(summary.sigma_z_a, pressure));
  summary.phi_b_deg = degrees(friction_angle(summary.sigma_z_b, pressure));
  summary.delta_phi_deg = summary.phi_b_deg - summary.phi_a_deg;
  summary.lateral_stress_shear = st.lateral_mean_shear;
  summary.lateral_stress_final =
      st.lateral_steps > 0 ? st.lateral_sum / static_cast<double>(st.lateral_steps) : 0.0;
  summary.total_steps = sim.step;
  summary.neighbor_builds = sim.neighbors.builds();
  summary.wall_seconds = record.wall_seconds + seconds_since(session_start);
  summary.times = sim.times;
  summary.session_steps = sim.step - first_step;
  if (series) series->flush();
  write_summary();
  return summary;
}

}  // namespace

RunSummary run_experiment(const Config& config, const RunOptions& options) {
  Simulation sim = build_simulation(config);
  Protocol protocol(config, sim);
  return execute(config, sim, protocol, RunRecord{}, Series::Create, options);
}

RunSummary resume_experiment(Checkpoint checkpoint, const RunOptions& options) {
  // The series to continue must be this checkpoint's run, not another's.
  if (!options.out_dir.empty()) {
    const std::string results = (fs::path(options.out_dir) / "results.h5").string();
    std::string stored;
    try {
      stored = config_hash(parse_saved_config(read_root_attribute(results, "config"), results));
    } catch (const std::exception& e) {
      throw CheckpointError(fmt::format("cannot continue {}: {}", results, e.what()));
    }
    if (stored != config_hash(checkpoint.config))
      throw CheckpointError(fmt::format(
          "the checkpoint belongs to another run: its config (hash {}) differs from the one "
          "{} was written with (hash {}); to start a new run from it use "
          "`vibrotriax run --from-checkpoint FILE --out NEWDIR`",
          config_hash(checkpoint.config), results, stored));
  }
  Protocol protocol(checkpoint.config, checkpoint.sim, checkpoint.protocol);
  return execute(checkpoint.config, checkpoint.sim, protocol, checkpoint.record,
                 Series::Continue, options);
}

RunSummary fork_experiment(Checkpoint checkpoint, const Config& config,
                           const RunOptions& options) {
  check_fork_config(checkpoint.config, config, checkpoint.protocol);
  Protocol protocol(config, checkpoint.sim, checkpoint.protocol);
  return execute(config, checkpoint.sim, protocol, checkpoint.record, Series::Create, options);
}

}  // namespace vt
