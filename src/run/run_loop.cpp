#include "run/detail/run_loop.hpp"

#include <algorithm>
#include <cmath>

#include <fmt/format.h>

#include "base/stop_signal.hpp"
#include "base/wait_policy.hpp"
#include "observe/energy_balance.hpp"
#include "observe/macroscopic.hpp"

namespace vt {

namespace {

using Clock = std::chrono::steady_clock;

double seconds_since(Clock::time_point start) {
  return std::chrono::duration<double>(Clock::now() - start).count();
}

// Adds the wall time of whatever it scopes to the step's output stage.
class OutputTimer {
 public:
  explicit OutputTimer(Simulation& sim) : sim_(sim) {}
  ~OutputTimer() { sim_.times.output += seconds_since(start_); }
  OutputTimer(const OutputTimer&) = delete;
  OutputTimer& operator=(const OutputTimer&) = delete;

 private:
  Simulation& sim_;
  Clock::time_point start_ = Clock::now();
};

// A fault a test asks for is checked before any file is written.
const std::string& out_dir_checked(const RunOptions& options, const Simulation& sim) {
  options.fault.check(sim);
  return options.out_dir;
}

}  // namespace

Interrupted::Interrupted(int sig, const std::string& path)
    : std::runtime_error(fmt::format("stopped by signal {} after writing {}", sig, path)),
      signal(sig),
      checkpoint(path) {}

RunLoop::RunLoop(const Config& config, Simulation& sim, Protocol& protocol, RunRecord record,
                 RunOutputs::Start start, const RunOptions& options)
    : config_(config),
      sim_(sim),
      protocol_(protocol),
      record_(std::move(record)),
      start_(start),
      options_(options),
      first_step_(sim.step),
      outputs_(out_dir_checked(options, sim), config, sim, start, record_,
               options.keep_checkpoints),
      checkpoint_clock_(options.checkpoints, sim.step, sim.dt),
      tuner_(options.threads) {}

RunSummary RunLoop::run() {
  if (options_.progress) options_.progress->begin(stage_label());
  try {
    start();
    while (!protocol_.finished()) {
      if ((options_.stop_at != ProtocolPoint::Never &&
           state_point(protocol_.state) == options_.stop_at) ||
          (options_.stop_after_stage >= 0 && protocol_.state.next_stage_pending &&
           protocol_.state.stage_index == options_.stop_after_stage))
        return stop_early();
      step();
    }
  } catch (const Interrupted&) {
    outputs_.flush();
    throw;
  } catch (const std::exception& error) {
    record_failure(error);
    throw;
  }
  return finish();
}

void RunLoop::start() {
  // A fork keeps the E_0 of the run it continues; a fresh run starts at rest
  // or, from a packing, with what it has.
  if (start_ == RunOutputs::Start::Fresh && sim_.step == 0)
    record_.initial_energy = kinetic_energy(sim_.particles) + elastic_energy(sim_);
  if (start_ != RunOutputs::Start::Fresh) return;
  last_ = sample();
  outputs_.snapshot(sim_, true);
}

// One step, then in this order: the sample and the snapshot of the new
// state, the stage record and its checkpoint (or a periodic one), and a
// clean stop if a signal came.
void RunLoop::step() {
  const std::string label = stage_label();
  const bool stage_ended = protocol_.advance();
  options_.fault.apply(sim_);
  {
    const OutputTimer timer(sim_);
    if (outputs_.sample_due(sim_, stage_ended)) last_ = sample();
    outputs_.snapshot(sim_, stage_ended);
  }
  if (const std::string note = tuner_.after_step(); !note.empty() && options_.progress)
    options_.progress->note(note);
  if (options_.progress && (sim_.step & 63) == 0) report_progress();
  if (stage_ended) {
    end_stage(label);
  } else if (checkpoint_clock_.due(sim_.step, session_seconds())) {
    checkpoint("");
  }
  if (const int sig = stop_signal(); sig != 0) throw Interrupted(sig, checkpoint(""));
}

// An observation of the state now: a row of the series, the statistics of
// points A and B, and the vibration period it falls in.
Observation RunLoop::sample() {
  const ProtocolState& st = protocol_.state;
  Observation o = observe(sim_, st, config_, record_.initial_energy);
  outputs_.sample(sim_, o);
  const auto values = network_values(o.network);
  const auto field = field_values(o.field);
  if (protocol_.current().ends_at_point_a && (st.next_stage_pending || st.finished)) {
    record_.network_at_a.clear();
    for (const auto& [name, value] : values) record_.network_at_a.push_back(value);
    record_.field_at_a.clear();
    for (const auto& [name, value] : field) record_.field_at_a.push_back(value);
  }
  if (protocol_.in_point_b_window()) {
    record_.network_window_sum.resize(values.size(), 0.0);
    for (std::size_t k = 0; k < values.size(); ++k) record_.network_window_sum[k] += values[k].second;
    // A window begun by a version without the field's variables has no mean of them.
    if (record_.field_window_sum.size() != field.size())
      record_.field_window_sum.assign(field.size(), record_.network_window_samples > 0 ? NAN : 0.0);
    for (std::size_t k = 0; k < field.size(); ++k) record_.field_window_sum[k] += field[k].second;
    ++record_.network_window_samples;
  }
  // The periods table reads the vibrated axis (vibration.axis), whose
  // stress and strain the columns named after z then hold.
  const auto axis = static_cast<std::size_t>(protocol_.vibration_axis());
  if (st.stage == Stage::Vibration)
    if (const auto period = add_period_sample(
            record_.period, protocol_.current().config.vibration.frequency,
            static_cast<double>(st.stage_start_step) * sim_.dt,
            {o.t, o.macro.stress[axis], o.macro.strain[axis], o.macro.volumetric_strain,
             o.network.sliding_fraction, o.network.contacts.anisotropy,
             o.field.granular_temperature, o.field.inertial_number})) {
      outputs_.period(*period);
      if (period->period >= 2) record_.settled.add(*period);
    }
  return o;
}

void RunLoop::end_stage(const std::string& label) {
  const std::int64_t steps = sim_.step - record_.stage_first_step;
  // A stage's end is always sampled: its last observation is this step's.
  record_.stages.push_back({label, steps, static_cast<double>(steps) * sim_.dt,
                            record_.stage_wall_seconds + seconds_since(stage_start_),
                            last_.energy});
  if (!config_.stages.empty()) record_stage_points(record_.stages.back());
  // A windowed stage's statistics are its own: a second vibration's
  // periods and point B do not mix with the first's.
  if (!protocol_.finished() && protocol_.upcoming().windowed) {
    record_.period = {};
    record_.settled = {};
    record_.network_window_sum.clear();
    record_.field_window_sum.clear();
    record_.network_window_samples = 0;
  }
  record_.stage_first_step = sim_.step;
  record_.stage_wall_seconds = 0.0;
  stage_start_ = Clock::now();
  if (options_.progress) {
    options_.progress->end(fmt::format("{} steps", steps));
    if (!protocol_.finished()) options_.progress->begin(stage_label());
  }
  checkpoint(stage_end_checkpoint(protocol_.program(),
                                  static_cast<std::size_t>(protocol_.state.stage_index)));
  tuner_.stage_changed();
}

// The ended stage's end, window and recovery, as the test program's
// analysis names its points by stage.
void RunLoop::record_stage_points(StageRecord& stage) const {
  const ProtocolState& st = protocol_.state;
  stage.end = {last_.macro.stress[2], last_.macro.strain[2], last_.macro.volumetric_strain};
  if (protocol_.current().windowed && st.window_steps > 0) {
    const auto n = static_cast<double>(st.window_steps);
    stage.window = {st.window_sum / n, st.window_eps_z_sum / n, st.window_eps_v_sum / n};
  }
  if (protocol_.current().recovers)
    stage.recovery_strain = st.recovery_strain >= 0.0 ? st.recovery_strain : INFINITY;
}

void RunLoop::report_progress() {
  const std::string detail =
      protocol_.state.stage == Stage::Compaction
          ? fmt::format("stress error {:.2e}", protocol_.last_stress_error())
          : fmt::format("eps_z {:+.5f}  sigma_z {:.0f} Pa",
                        std::log(sim_.cell.length(2) / protocol_.state.reference_length[2]),
                        sim_.cell.stress(2));
  options_.progress->update(protocol_.progress(), detail);
}

std::string RunLoop::checkpoint(const std::string& name) {
  std::string path;
  {
    const OutputTimer timer(sim_);
    path = outputs_.checkpoint(name, config_, sim_, protocol_.state, record_now());
  }
  checkpoint_clock_.written(sim_.step, session_seconds());
  tuner_.discard_window();
  return path;
}

// The session's threads: the plan's count (the tuner may have used fewer
// by the end) and what the machine did.
void RunLoop::describe_host(RunSummary& summary) const {
  const ThreadReport& r = tuner_.report();
  if (options_.threads.threads > 0) summary.threads = options_.threads.threads;
  summary.host = {options_.threads.source, wait_policy_description(), options_.threads.tuned,
                  r.threads_final, r.switches, r.oversubscribed_seconds};
}

void RunLoop::record_failure(const std::exception& error) {
  RunSummary summary = summarize_progress(config_, sim_, record_,
                                          record_.wall_seconds + session_seconds(),
                                          sim_.step - first_step_);
  summary.status = "failed";
  summary.error = error.what();
  describe_host(summary);
  outputs_.flush_after_failure();
  outputs_.write_summary(summary);
}

RunSummary RunLoop::finish() {
  RunSummary summary =
      summarize_completed(config_, sim_, protocol_.state, record_,
                          record_.wall_seconds + session_seconds(), sim_.step - first_step_);
  describe_host(summary);
  outputs_.flush();
  outputs_.write_summary(summary);
  return summary;
}

// Stopped where options.stop_at asked: the state's checkpoint is written
// (the stage end's), the summary says how far the run went.
RunSummary RunLoop::stop_early() {
  RunSummary summary = summarize_progress(config_, sim_, record_,
                                          record_.wall_seconds + session_seconds(),
                                          sim_.step - first_step_);
  summary.status = "stopped";
  describe_host(summary);
  summary.stopped_at = options_.stop_after_stage >= 0
                           ? "the end of " + protocol_.current().label
                           : std::string(point_name(options_.stop_at));
  outputs_.flush();
  outputs_.write_summary(summary);
  if (options_.progress) options_.progress->end(fmt::format("stopped at {}", summary.stopped_at));
  return summary;
}

// The record as it stands now, for a checkpoint.
RunRecord RunLoop::record_now() const {
  RunRecord r = record_;
  r.series_rows = outputs_.series_rows();
  r.period_rows = outputs_.period_rows();
  r.stage_wall_seconds += seconds_since(stage_start_);
  r.wall_seconds += session_seconds();
  return r;
}

double RunLoop::session_seconds() const { return seconds_since(session_start_); }

std::string RunLoop::stage_label() const { return protocol_.upcoming().label; }

}  // namespace vt
