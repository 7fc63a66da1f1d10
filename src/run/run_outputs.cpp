#include "run/detail/run_outputs.hpp"

#include <algorithm>
#include <cmath>
#include <filesystem>

#include <fmt/format.h>

#include "config/test_program.hpp"
#include "io/atomic_file.hpp"
#include "run/detail/observation.hpp"

namespace vt {

namespace fs = std::filesystem;

std::int64_t sample_interval(const Config& c, double dt) {
  if (c.output.sample_every > 0) return c.output.sample_every;
  // A test program's fastest vibration gets its 20 samples a period too.
  double frequency = c.vibration.frequency;
  for (const PlannedStage& stage : plan_program(c))
    if (stage.kind == StageKind::vibration)
      frequency = std::max(frequency, stage.config.vibration.frequency);
  return std::max<std::int64_t>(1, std::llround(1.0 / (20.0 * frequency * dt)));
}

namespace {

std::vector<SeriesTable> result_tables(const TableLayout& layout) {
  return {{"series", series_columns(layout)}, {"periods", period_columns(layout)}};
}

std::vector<std::size_t> widths_of(const std::vector<SeriesTable>& tables) {
  std::vector<std::size_t> widths;
  widths.reserve(tables.size());
  for (const SeriesTable& t : tables) widths.push_back(t.columns.size());
  return widths;
}

std::string journal_path(const std::string& dir) {
  return (fs::path(dir) / "results.journal").string();
}

// The rows of results.h5's tables, row-major: a run of a version before
// the journal, whose results.h5 was just cut back, gets its journal from them.
std::vector<std::vector<double>> rows_of(const std::string& results,
                                         const std::vector<SeriesTable>& tables) {
  std::vector<std::vector<double>> rows;
  for (const SeriesTable& t : tables) {
    std::vector<std::vector<double>> columns;
    for (const SeriesColumn& c : t.columns)
      columns.push_back(read_series_column(results, c.name, t.group));
    const std::size_t n = columns.empty() ? 0 : columns[0].size();
    rows.emplace_back();
    for (std::size_t r = 0; r < n; ++r)
      for (const auto& column : columns) rows.back().push_back(column[r]);
  }
  return rows;
}

}  // namespace

std::string stored_run_config(const std::string& dir) {
  const std::string journal = journal_path(dir);
  if (fs::exists(journal)) {
    // The tables' widths, which the header is checked against, depend on
    // the config it holds and the version that began it (the layouts). The
    // plain layout's error is the one reported.
    for (const bool field : {false, true})
      for (const bool rolling : {true, false})
        for (const bool periodic : {true, false}) {
          try {
            return RowJournal::read(journal, widths_of(result_tables({rolling, periodic, field})),
                                    RowJournal::Part::header)
                .config_toml;
          } catch (const std::runtime_error&) {
            if (!rolling && !periodic && field) throw;
          }
        }
  }
  return read_root_attribute((fs::path(dir) / "results.h5").string(), "config");
}

TableLayout continued_layout(const std::string& dir, TableLayout layout) {
  const std::string journal = journal_path(dir);
  if (fs::exists(journal)) {
    const auto fits = [&](const TableLayout& l) {
      try {
        RowJournal::read(journal, widths_of(result_tables(l)), RowJournal::Part::header);
        return true;
      } catch (const std::runtime_error&) {
        return false;
      }
    };
    // A journal that fits neither is reported by the read of the current layout.
    if (!fits(layout) && fits({layout.rolling, layout.periodic, false})) layout.field = false;
    return layout;
  }
  try {
    read_series_column((fs::path(dir) / "results.h5").string(), "granular_temperature", "series");
  } catch (const std::exception&) {
    layout.field = false;
  }
  return layout;
}

RunOutputs::RunOutputs(const std::string& dir, const Config& config, const Simulation& sim,
                       Start start, const RunRecord& record, int keep_checkpoints)
    : dir_(dir),
      config_(config),
      every_(sample_interval(config, sim.dt)),
      layout_{sim.material.rolling_friction > 0.0, sim.cell.periodic, true,
              std::any_of(config.stages.begin(), config.stages.end(),
                          [](const StageSpec& s) { return s.kind == StageKind::rest; })} {
  if (dir_.empty()) return;
  const fs::path out(dir_);
  const std::string results = (out / "results.h5").string();
  const std::string journal = journal_path(dir_);
  if (start != Start::Fresh) layout_ = continued_layout(dir_, layout_);
  const std::vector<SeriesTable> tables = result_tables(layout_);
  const std::vector<std::size_t> widths = widths_of(tables);
  const std::vector<std::pair<std::string, std::string>> attributes{
      {"config", to_toml(config)}, {"code_version", VIBROTRIAX_VERSION}};
  if (start == Start::Fresh) {
    series_ = std::make_unique<SeriesFile>(results, tables, attributes);
    journal_ = std::make_unique<RowJournal>(journal, widths, to_toml(config));
  } else if (fs::exists(journal)) {
    // Whatever state results.h5 is in, it is made anew from the journal's
    // rows up to the checkpoint.
    RowJournal::Contents kept = RowJournal::read(journal, widths);
    const std::int64_t keep[] = {record.series_rows, record.period_rows};
    for (std::size_t k = 0; k < tables.size(); ++k) {
      const auto have = static_cast<std::int64_t>(kept.rows[k].size() / widths[k]);
      if (have < keep[k])
        throw std::runtime_error(fmt::format(
            "{}: holds {} rows of '{}', the checkpoint counts {}{}: resume from an older "
            "checkpoint (resume --from)",
            journal, have, tables[k].group, keep[k],
            kept.damage.empty() ? "" : " (it ends in " + kept.damage + ")"));
      kept.rows[k].resize(static_cast<std::size_t>(keep[k]) * widths[k]);
    }
    series_ = std::make_unique<SeriesFile>(results, tables, attributes);
    for (std::size_t k = 0; k < tables.size(); ++k)
      for (std::size_t first = 0; first < kept.rows[k].size(); first += widths[k])
        series_->append(k, std::span(kept.rows[k]).subspan(first, widths[k]));
    series_->flush();
    journal_ = std::make_unique<RowJournal>(journal, widths, to_toml(config), kept.rows);
  } else {
    series_ = std::make_unique<SeriesFile>(
        SeriesFile::Reopen{}, results, tables,
        std::vector<std::int64_t>{record.series_rows, record.period_rows});
    series_->flush();
    journal_ = std::make_unique<RowJournal>(journal, widths, to_toml(config), rows_of(results, tables));
  }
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
  if (!series_) return;
  const std::vector<double> row = series_row(sim, observation, layout_);
  series_->append(kSeries, row);
  journal_->append(kSeries, row);
}

void RunOutputs::period(const PeriodResponse& response) {
  if (!series_) return;
  const std::vector<double> row = period_row(response, layout_);
  series_->append(kPeriods, row);
  journal_->append(kPeriods, row);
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
  // The checkpoint's samples must be durable first: in the journal, which a
  // resumed run rebuilds results.h5 from.
  journal_->sync();
  series_->flush();
  return name.empty() ? checkpoints_->save_periodic(config, sim, protocol, record)
                      : checkpoints_->save_named(name, config, sim, protocol, record);
}

void RunOutputs::flush() {
  if (!series_) return;
  journal_->sync();
  series_->flush();
}

void RunOutputs::flush_after_failure() noexcept {
  if (!series_) return;
  // The failure being reported may be one of these writes: said once.
  bool said = series_->flush_failed() || journal_->failed();
  const auto attempt = [&](auto&& write) {
    try {
      write();
    } catch (const std::exception& error) {
      if (!said) fmt::print(stderr, "vibrotriax: {}\n", error.what());
      said = true;
    }
  };
  attempt([&] { journal_->sync(); });
  attempt([&] { series_->flush(); });
}

void RunOutputs::write_summary(const RunSummary& summary) const {
  if (!dir_.empty())
    write_file_atomically((fs::path(dir_) / "summary.json").string(), to_text(summary.to_json()));
}

}  // namespace vt
