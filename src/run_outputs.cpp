#include "vibrotriax/run_outputs.hpp"

#include <algorithm>
#include <cmath>
#include <filesystem>

#include <fmt/format.h>

#include "vibrotriax/atomic_file.hpp"
#include "vibrotriax/series_record.hpp"

namespace vt {

namespace fs = std::filesystem;

std::int64_t sample_interval(const Config& c, double dt) {
  if (c.output.sample_every > 0) return c.output.sample_every;
  return std::max<std::int64_t>(1, std::llround(1.0 / (20.0 * c.vibration.frequency * dt)));
}

RunOutputs::RunOutputs(const std::string& dir, const Config& config, const Simulation& sim,
                       Start start, const RunRecord& record, int keep_checkpoints)
    : dir_(dir), config_(config), every_(sample_interval(config, sim.dt)) {
  if (dir_.empty()) return;
  const fs::path out(dir_);
  const std::string results = (out / "results.h5").string();
  std::vector<SeriesTable> tables{{"series", series_columns()}, {"periods", period_columns()}};
  if (start == Start::Fresh)
    series_ = std::make_unique<SeriesFile>(
        results, std::move(tables),
        std::vector<std::pair<std::string, std::string>>{{"config", to_toml(config)},
                                                         {"code_version", VIBROTRIAX_VERSION}});
  else
    series_ = std::make_unique<SeriesFile>(
        SeriesFile::Reopen{}, results, std::move(tables),
        std::vector<std::int64_t>{record.series_rows, record.period_rows});
  checkpoints_ = std::make_unique<CheckpointStore>(dir_, keep_checkpoints);
  const Config::Output& output = config.output;
  if (output.snapshot_every > 0 || output.snapshot_stage_ends) {
    const std::string path = (out / "snapshots.h5").string();
    if (start == Start::Fresh || !fs::exists(path))
      snapshots_ = std::make_unique<SnapshotFile>(path, output.snapshot_contacts);
    else
      snapshots_ = std::make_unique<SnapshotFile>(SnapshotFile::Reopen{}, path,
                                                  output.snapshot_contacts, sim.step);
  }
}

void RunOutputs::sample(const Simulation& sim, const Observation& observation) {
  if (series_) series_->append(kSeries, series_row(sim, observation));
}

void RunOutputs::period(const PeriodResponse& response) {
  if (series_) series_->append(kPeriods, period_row(response));
}

void RunOutputs::snapshot(const Simulation& sim, bool stage_boundary) {
  const Config::Output& output = config_.output;
  const bool due = (output.snapshot_every > 0 && sim.step % output.snapshot_every == 0) ||
                   (stage_boundary && output.snapshot_stage_ends);
  if (snapshots_ && due) snapshots_->write(sim);
}

std::string RunOutputs::checkpoint(const std::string& name, const Config& config,
                                   const Simulation& sim, const ProtocolState& protocol,
                                   const RunRecord& record) {
  if (!checkpoints_) return "";
  series_->flush();  // the checkpoint's samples must be on disk first
  return name.empty() ? checkpoints_->save_periodic(config, sim, protocol, record)
                      : checkpoints_->save_named(name, config, sim, protocol, record);
}

void RunOutputs::flush() {
  if (series_) series_->flush();
}

void RunOutputs::flush_after_failure() noexcept {
  if (!series_) return;
  const bool had_failed = series_->flush_failed();
  try {
    series_->flush();
  } catch (const std::exception& error) {
    if (!had_failed) fmt::print(stderr, "vibrotriax: {}\n", error.what());
  }
}

void RunOutputs::write_summary(const RunSummary& summary) const {
  if (!dir_.empty())
    write_file_atomically((fs::path(dir_) / "summary.json").string(), to_text(summary.to_json()));
}

}  // namespace vt
