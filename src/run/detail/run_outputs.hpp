// What a run writes into its directory: the time series (results.h5, and
// its journal results.journal), the ParaView snapshots (snapshots.h5 +
// .xdmf), the checkpoints and summary.json. The rules that keep them
// consistent with one another are here, once: a checkpoint is written only
// after the samples it counts are durable in the journal, and a continued
// run rebuilds results.h5 from the journal's rows up to its checkpoint (so
// nothing a crash did to results.h5 is carried on) and cuts the snapshots
// back to it.
#pragma once

#include <cstdint>
#include <memory>
#include <string>

#include "checkpoint/checkpoint_store.hpp"
#include "config/config.hpp"
#include "engine/simulation.hpp"
#include "io/row_journal.hpp"
#include "io/series_file.hpp"
#include "io/snapshot_file.hpp"
#include "protocol/protocol.hpp"
#include "protocol/run_record.hpp"
#include "run/detail/observation.hpp"
#include "run/run_summary.hpp"

namespace vt {

// Steps between samples: output.sample_every, or about 20 per vibration period.
std::int64_t sample_interval(const Config& config, double dt);

// The config (TOML) the run in `dir` was started with: from its journal, or
// from results.h5 for a run of a version before the journal. Throws
// std::runtime_error naming the file when neither can be read.
std::string stored_run_config(const std::string& dir);

// The tables' layout a run in `dir` continues with, `current` being this
// version's for its config: a run begun by a version before the field's
// variables (its journal's widths say so, or results.h5's columns for one
// before the journal) goes on without them.
TableLayout continued_layout(const std::string& dir, TableLayout current);

class RunOutputs {
 public:
  // The outputs of a run in `dir`; none at all when `dir` is empty. A fresh
  // run creates them; a continued one keeps the rows of results.h5 that the
  // record counts and the snapshot frames up to `sim.step`.
  enum class Start { Fresh, Continue };
  RunOutputs(const std::string& dir, const Config& config, const Simulation& sim, Start start,
             const RunRecord& record, int keep_checkpoints);

  // Whether the run samples at this step: every sample_interval steps and at
  // each stage end.
  bool sample_due(const Simulation& sim, bool stage_ended) const {
    return stage_ended || sim.step % every_ == 0;
  }
  // A row of `series`, and of `periods`.
  void sample(const Simulation& sim, const Observation& observation);
  void period(const PeriodResponse& response);
  // A snapshot frame, when one is due: every output.snapshot_every steps
  // and, with output.snapshot_stage_ends, at the start and each stage end.
  void snapshot(const Simulation& sim, bool stage_boundary);
  std::int64_t series_rows() const { return series_ ? series_->rows_written(kSeries) : 0; }
  std::int64_t period_rows() const { return series_ ? series_->rows_written(kPeriods) : 0; }

  // Writes a checkpoint (named, or periodic when `name` is empty) and
  // returns its path ("" when the run writes no files).
  std::string checkpoint(const std::string& name, const Config& config, const Simulation& sim,
                         const ProtocolState& protocol, const RunRecord& record);

  void flush();
  // After a failure, which may be the series itself (a full disk): flushes
  // what it can, and prints a flush error only if it is news.
  void flush_after_failure() noexcept;
  void write_summary(const RunSummary& summary) const;

 private:
  static constexpr std::size_t kSeries = 0, kPeriods = 1;  // the tables of results.h5
  std::string dir_;
  const Config& config_;
  std::int64_t every_;
  TableLayout layout_;  // the columns of the tables, kept from the run's start
  std::unique_ptr<SeriesFile> series_;
  std::unique_ptr<RowJournal> journal_;
  std::unique_ptr<SnapshotFile> snapshots_;
  std::unique_ptr<CheckpointStore> checkpoints_;
};

}  // namespace vt
