#include "run/modes.hpp"

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <numbers>
#include <vector>

#include <fmt/format.h>

#include "io/atomic_file.hpp"
#include "io/json.hpp"
#include "io/series_file.hpp"
#include "protocol/fork_points.hpp"
#include "run/experiment.hpp"
#include "setup/specimen_checks.hpp"

namespace vt {

namespace fs = std::filesystem;

namespace {

// The run's config for a pulse of `strain`: the saved one with the
// vibration made a pulse on the same axis, sampled at least 16 times a
// pulse period, and, from the end of compaction, a shear too short to
// matter.
Config pulse_config(const Checkpoint& checkpoint, const ModesRequest& request, bool compacted,
                    double strain) {
  const double omega = 2.0 * std::numbers::pi * request.pulse_frequency;
  const auto every = std::max<std::int64_t>(
      1, static_cast<std::int64_t>(1.0 / (16.0 * request.pulse_frequency * checkpoint.sim.dt)));
  std::vector<std::string> sets = {
      "vibration.enabled=true",
      "vibration.mode=\"pulse\"",
      fmt::format("vibration.frequency={}", request.pulse_frequency),
      fmt::format("vibration.amplitude={}", omega * strain),
      fmt::format("vibration.duration={}", request.duration),
      "vibration.window_periods=1",
      fmt::format("output.sample_every={}", every),
      "output.snapshot_every=0",
      "output.snapshot_stage_ends=false"};
  if (compacted) sets.push_back("shear.axial_strain=1e-9");
  // A test program: its stages up to the state, then the (shear and) pulse.
  Config saved = checkpoint.config;
  if (!saved.stages.empty()) {
    saved.stages.resize(static_cast<std::size_t>(checkpoint.protocol.stage_index) + 1);
    if (compacted) saved.stages.push_back({StageKind::shear, {}, {}});
    saved.stages.push_back({StageKind::vibration, {}, {}});
  }
  return parse_saved_config(to_toml(saved), "the checkpoint's config", sets);
}

// One pulse (of request.pulse_frequency): the pulsed run in
// options.out_dir and its twin without the pulse in DIR/at-rest. A state saved at A still creeps
// (its stress relaxes once the shear stops): the difference of the two,
// sample by sample, is the pulse's response alone (the runs are
// deterministic). The record starts half a pulse period after the pulse
// (one period from the vibration's start, the last shear row), once the
// walls' stop has passed.
RingDown ring_down_after_pulse(const Checkpoint& checkpoint, const ModesRequest& request,
                               bool compacted, const std::string& axis,
                               const RunOptions& options) {
  const double pulse_frequency = request.pulse_frequency;
  const Config pulsed = pulse_config(checkpoint, request, compacted, request.strain);
  const Config at_rest = pulse_config(checkpoint, request, compacted, 0.0);
  check_fork_config(checkpoint.config, pulsed, checkpoint.protocol);
  RunOptions twin = options;
  twin.out_dir = (fs::path(options.out_dir) / "at-rest").string();
  twin.progress = nullptr;
  fs::create_directories(twin.out_dir);
  fork_experiment(checkpoint, at_rest, twin);
  fork_experiment(checkpoint, pulsed, options);
  const auto series = [](const std::string& dir, const std::string& name) {
    return read_series_column((fs::path(dir) / "results.h5").string(), name, "series");
  };
  const std::vector<double> stress = series(options.out_dir, "sigma_" + axis);
  const std::vector<double> rest = series(twin.out_dir, "sigma_" + axis);
  const std::vector<double> t = series(options.out_dir, "t");
  const std::vector<double> stage = series(options.out_dir, "phase");
  double start = 0.0;
  for (std::size_t r = 0; r < t.size(); ++r)
    if (stage[r] == 2.0) start = t[r];
  std::vector<double> tr, yr;
  for (std::size_t r = 0; r < t.size() && r < rest.size(); ++r)
    if (stage[r] == 3.0 && t[r] >= start + 1.5 / pulse_frequency) {
      tr.push_back(t[r]);
      yr.push_back(stress[r] - rest[r]);
    }
  return analyse_ring_down(tr, yr);
}

}  // namespace

ModesResult measure_modes(const Checkpoint& checkpoint, const ModesRequest& request,
                          const RunOptions& options) {
  const ProtocolPoint point = state_point(checkpoint.protocol);
  if (point != ProtocolPoint::PointA && point != ProtocolPoint::EndOfCompaction)
    throw ConfigError(fmt::format("modes needs a state at the end of compaction or at point A "
                                  "(end-compaction.h5, point-A.h5), not one in {}",
                                  point_name(point)));
  if (checkpoint.config.cell.boundary == Boundary::periodic)
    throw ConfigError("modes: a periodic cell strains homogeneously, so a pulse of its faces "
                      "starts no wave between them to ring down; measure f_1 with walls");
  if (!(request.strain > 0.0) || !(request.pulse_frequency >= 0.0) || !(request.duration > 0.0))
    throw ConfigError("modes: --strain and --duration must be positive, --pulse-frequency not "
                      "negative");
  ModesResult result;
  result.state = point == ProtocolPoint::PointA ? "point-A" : "end-compaction";
  result.axis = std::string(name_of(checkpoint.config.vibration.axis));
  result.time = static_cast<double>(checkpoint.sim.step) * checkpoint.sim.dt;
  const bool compacted = point == ProtocolPoint::EndOfCompaction;
  // Automatic: a first pulse at 2 kHz finds the mode, a second at twice its
  // frequency measures it (a pulse of about the mode's half period excites
  // it cleanly; a far shorter one stirs the grain-scale motion, which then
  // swamps the wall stress).
  ModesRequest pulse = request;
  const bool automatic = pulse.pulse_frequency == 0.0;
  if (automatic) {
    pulse.pulse_frequency = 2000.0;
    result.mode = ring_down_after_pulse(checkpoint, pulse, compacted, result.axis, options);
    if (result.mode.rang()) pulse.pulse_frequency = 2.0 * result.mode.frequency;
  }
  if (!automatic || result.mode.rang())
    result.mode = ring_down_after_pulse(checkpoint, pulse, compacted, result.axis, options);
  result.pulse_frequency = pulse.pulse_frequency;

  const Json json = {{"state", result.state},
                     {"state_time_s", result.time},
                     {"axis", result.axis},
                     {"rang", result.mode.rang()},
                     {"first_mode_hz", result.mode.rang() ? result.mode.frequency : NAN},
                     {"damping_ratio", result.mode.rang() ? result.mode.damping_ratio : NAN},
                     {"cycles_recorded", result.mode.cycles},
                     {"pulse_strain", request.strain},
                     {"pulse_frequency_hz", result.pulse_frequency},
                     {"record_seconds", request.duration}};
  write_file_atomically((fs::path(options.out_dir) / "modes.json").string(), to_text(json));
  return result;
}

double measured_first_mode(const std::string& dir) {
  const fs::path path = fs::path(dir) / "modes.json";
  if (!fs::exists(path)) return NAN;
  try {
    return number_at(read_json_file(path.string()), {"first_mode_hz"});
  } catch (const JsonError&) {
    return NAN;
  }
}

}  // namespace vt
