#include "vibrotriax/series_file.hpp"

#include <fmt/format.h>

#include <cmath>
#include <cstdio>
#include <stdexcept>
#include <string>
#include <utility>
#include <vector>

#include "hdf5_archive.hpp"

namespace vt {

namespace {

// Enough rows to amortise the cost of extending every dataset, few enough
// that a crash loses only seconds of a run.
constexpr std::int64_t kAutoFlushRows = 1024;

}  // namespace

struct SeriesFile::Storage {
  h5::File file;
  std::vector<h5::Column> columns;
};

SeriesFile::SeriesFile(const std::string& path, std::vector<SeriesColumn> columns,
                       const std::vector<std::pair<std::string, std::string>>& root_attributes)
    : path_(path), columns_(std::move(columns)) {
  if (columns_.empty()) throw std::invalid_argument(path_ + ": a series needs at least one column");
  h5::File file = h5::File::create(path_, {.unsieved = false});
  for (const auto& [name, value] : root_attributes) file.set_attribute(name, value);
  file.create_group("series");
  std::vector<h5::Column> datasets;
  for (const SeriesColumn& column : columns_)
    datasets.push_back(h5::Column::create(file, "series/" + column.name, column.integer,
                                          {column.unit, column.description}));
  // Make the empty but valid file visible at once, so that a run that dies
  // before its first flush still leaves a readable file with its config.
  file.flush();
  storage_ = std::make_unique<Storage>(Storage{std::move(file), std::move(datasets)});
}

SeriesFile::SeriesFile(Reopen, const std::string& path, std::vector<SeriesColumn> columns,
                       std::int64_t keep_rows)
    : path_(path), columns_(std::move(columns)) {
  h5::File file = h5::File::open(path_, true, {.unsieved = false},
                                 "cannot reopen the series to continue it");
  std::vector<h5::Column> datasets;
  for (const SeriesColumn& column : columns_) {
    h5::Column dataset = h5::Column::open(file, "series/" + column.name, column.integer);
    const std::int64_t rows = dataset.rows();
    if (rows < keep_rows)
      throw std::runtime_error(fmt::format(
          "{}: 'series/{}' has {} rows, the checkpoint expects at least {}: the results file "
          "is older than the checkpoint",
          path_, column.name, rows, keep_rows));
    dataset.resize(keep_rows);
    datasets.push_back(std::move(dataset));
  }
  rows_on_disk_ = keep_rows;
  file.flush();
  storage_ = std::make_unique<Storage>(Storage{std::move(file), std::move(datasets)});
}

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

std::int64_t SeriesFile::pending_rows() const {
  return static_cast<std::int64_t>(pending_.size() / columns_.size());
}

void SeriesFile::append(std::span<const double> row) {
  if (row.size() != columns_.size())
    throw std::invalid_argument(path_ + ": row has " + std::to_string(row.size()) +
                                " values, the series has " + std::to_string(columns_.size()) +
                                " columns");
  for (std::size_t i = 0; i < row.size(); ++i) {
    // Converting a non-integral or out-of-range double to int64 would silently
    // change the value (or be undefined), so refuse it here, at the caller.
    // 2^63 is exactly representable; the valid range is [-2^63, 2^63).
    const double value = row[i];
    if (columns_[i].integer &&
        !(std::trunc(value) == value && value >= -9223372036854775808.0 &&
          value < 9223372036854775808.0))
      throw std::invalid_argument(path_ + ": column '" + columns_[i].name +
                                  "' is integer, got " + fmt::format("{}", value));
  }
  pending_.insert(pending_.end(), row.begin(), row.end());
  if (pending_rows() >= kAutoFlushRows) flush();
}

void SeriesFile::flush() {
  if (!storage_) return;
  flush_failed_ = true;  // until the flush below gets through
  const std::int64_t rows = pending_rows();
  if (rows > 0) {
    // The buffer is row-major; each dataset wants one contiguous column.
    std::vector<double> column(static_cast<std::size_t>(rows));
    for (std::size_t c = 0; c < columns_.size(); ++c) {
      for (std::size_t r = 0; r < column.size(); ++r) column[r] = pending_[r * columns_.size() + c];
      storage_->columns[c].write(rows_on_disk_, column);
    }
    // Only now are all columns the same length again. On a throw above the
    // rows stay pending and a later flush rewrites them at the same offset.
    rows_on_disk_ += rows;
    pending_.clear();
  }
  storage_->file.flush();
  flush_failed_ = false;
}

std::vector<double> read_series_column(const std::string& path, const std::string& name) {
  // HDF5 converts int64 columns to double in the read.
  return h5::File::open(path, false, {.unsieved = false}).read<double>("series/" + name);
}

std::string read_root_attribute(const std::string& path, const std::string& name) {
  return h5::File::open(path, false, {.unsieved = false}).string_attribute(name);
}

}  // namespace vt
