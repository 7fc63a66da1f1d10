#include "io/series_file.hpp"

#include <fmt/format.h>

#include <cmath>
#include <cstdio>
#include <stdexcept>
#include <string>
#include <utility>
#include <vector>

#include "base/test_hooks.hpp"
#include "io/hdf5_archive.hpp"

namespace vt {

namespace {

// Enough rows to amortise the cost of extending every dataset, few enough
// that a crash loses only seconds of a run.
constexpr std::int64_t kAutoFlushRows = 1024;

}  // namespace

struct SeriesFile::Storage {
  h5::File file;
  std::vector<std::vector<h5::Column>> columns;  // per table
};

std::int64_t SeriesFile::Table::pending_rows() const {
  return static_cast<std::int64_t>(pending.size() / spec.columns.size());
}

SeriesFile::SeriesFile(const std::string& path, std::vector<SeriesTable> tables,
                       const std::vector<std::pair<std::string, std::string>>& root_attributes)
    : path_(path) {
  for (SeriesTable& t : tables) {
    if (t.columns.empty())
      throw std::invalid_argument(path_ + ": a series needs at least one column");
    tables_.push_back({std::move(t), {}, 0});
  }
  h5::File file = h5::File::create(path_, {.unsieved = false});
  for (const auto& [name, value] : root_attributes) file.set_attribute(name, value);
  std::vector<std::vector<h5::Column>> datasets;
  for (const Table& t : tables_) {
    file.create_group(t.spec.group);
    datasets.emplace_back();
    for (const SeriesColumn& column : t.spec.columns)
      datasets.back().push_back(h5::Column::create(file, t.spec.group + "/" + column.name,
                                                   column.integer,
                                                   {column.unit, column.description}));
  }
  // Make the empty but valid file visible at once, so that a run that dies
  // before its first flush still leaves a readable file with its config.
  file.flush();
  storage_ = std::make_unique<Storage>(Storage{std::move(file), std::move(datasets)});
}

SeriesFile::SeriesFile(const std::string& path, std::vector<SeriesColumn> columns,
                       const std::vector<std::pair<std::string, std::string>>& root_attributes)
    : SeriesFile(path, std::vector<SeriesTable>{{"series", std::move(columns)}}, root_attributes) {}

SeriesFile::SeriesFile(Reopen, const std::string& path, std::vector<SeriesTable> tables,
                       const std::vector<std::int64_t>& keep_rows)
    : path_(path) {
  h5::File file = h5::File::open(path_, true, {.unsieved = false},
                                 "cannot reopen the series to continue it");
  std::vector<std::vector<h5::Column>> datasets;
  for (std::size_t k = 0; k < tables.size(); ++k) {
    datasets.emplace_back();
    for (const SeriesColumn& column : tables[k].columns) {
      const std::string name = tables[k].group + "/" + column.name;
      h5::Column dataset = h5::Column::open(file, name, column.integer);
      const std::int64_t rows = dataset.rows();
      if (rows < keep_rows[k])
        throw std::runtime_error(fmt::format(
            "{}: '{}' has {} rows, the checkpoint expects at least {}: the results file is "
            "older than the checkpoint",
            path_, name, rows, keep_rows[k]));
      dataset.resize(keep_rows[k]);
      datasets.back().push_back(std::move(dataset));
    }
    tables_.push_back({std::move(tables[k]), {}, keep_rows[k]});
  }
  file.flush();
  storage_ = std::make_unique<Storage>(Storage{std::move(file), std::move(datasets)});
}

SeriesFile::SeriesFile(Reopen reopen, const std::string& path, std::vector<SeriesColumn> columns,
                       std::int64_t keep_rows)
    : SeriesFile(reopen, path, std::vector<SeriesTable>{{"series", std::move(columns)}},
                 std::vector<std::int64_t>{keep_rows}) {}

SeriesFile::~SeriesFile() {
  const bool already_reported = flush_failed_;
  try {
    flush();
  } catch (const std::exception& error) {
    // A destructor must not throw; say at least that samples were lost,
    // unless the caller already has this failure to report.
    if (!already_reported) std::fprintf(stderr, "vibrotriax: %s\n", error.what());
  }
}

std::int64_t SeriesFile::rows_written(std::size_t table) const {
  return tables_[table].rows_on_disk + tables_[table].pending_rows();
}

void SeriesFile::append(std::size_t table, std::span<const double> row) {
  Table& t = tables_.at(table);
  const std::vector<SeriesColumn>& columns = t.spec.columns;
  if (row.size() != columns.size())
    throw std::invalid_argument(path_ + ": row has " + std::to_string(row.size()) +
                                " values, the series has " + std::to_string(columns.size()) +
                                " columns");
  for (std::size_t i = 0; i < row.size(); ++i) {
    // Converting a non-integral or out-of-range double to int64 would silently
    // change the value (or be undefined), so refuse it here, at the caller.
    // 2^63 is exactly representable; the valid range is [-2^63, 2^63).
    const double value = row[i];
    if (columns[i].integer &&
        !(std::trunc(value) == value && value >= -9223372036854775808.0 &&
          value < 9223372036854775808.0))
      throw std::invalid_argument(path_ + ": column '" + columns[i].name +
                                  "' is integer, got " + fmt::format("{}", value));
  }
  t.pending.insert(t.pending.end(), row.begin(), row.end());
  if (t.pending_rows() >= kAutoFlushRows) flush();
}

void SeriesFile::write_pending(std::size_t table) {
  Table& t = tables_[table];
  const std::int64_t rows = t.pending_rows();
  if (rows == 0) return;
  const std::size_t width = t.spec.columns.size();
  // The buffer is row-major; each dataset wants one contiguous column.
  std::vector<double> column(static_cast<std::size_t>(rows));
  for (std::size_t c = 0; c < width; ++c) {
    delay_write_for_tests();
    for (std::size_t r = 0; r < column.size(); ++r) column[r] = t.pending[r * width + c];
    storage_->columns[table][c].write(t.rows_on_disk, column);
  }
  // Only now are all columns the same length again. On a throw above the
  // rows stay pending and a later flush rewrites them at the same offset.
  t.rows_on_disk += rows;
  t.pending.clear();
}

void SeriesFile::flush() {
  if (!storage_) return;
  flush_failed_ = true;  // until the flush below gets through
  for (std::size_t k = 0; k < tables_.size(); ++k) write_pending(k);
  storage_->file.flush();
  flush_failed_ = false;
}

std::vector<double> read_series_column(const std::string& path, const std::string& name,
                                       const std::string& group) {
  // HDF5 converts int64 columns to double in the read.
  return h5::File::open(path, false, {.unsieved = false}).read<double>(group + "/" + name);
}

std::string read_root_attribute(const std::string& path, const std::string& name) {
  return h5::File::open(path, false, {.unsieved = false}).string_attribute(name);
}

}  // namespace vt
