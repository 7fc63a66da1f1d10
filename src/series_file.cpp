#include "vibrotriax/series_file.hpp"

#include "hdf5_util.hpp"

#include <fmt/format.h>
#include <hdf5.h>

#include <cmath>
#include <cstdio>
#include <stdexcept>
#include <string>
#include <type_traits>
#include <utility>
#include <vector>

namespace vt {

using namespace hdf5;

// The header stores HDF5 handles as int64 so that it need not include hdf5.h.
static_assert(std::is_same_v<hid_t, std::int64_t>, "hid_t must be 64-bit (HDF5 >= 1.10)");

namespace {

// Enough rows to amortise the cost of extending every dataset, few enough
// that a crash loses only seconds of a run.
constexpr std::int64_t kAutoFlushRows = 1024;
// 32 KiB of float64 per chunk: large enough for fast sequential reads, small
// enough that a short run does not waste much space on a half-empty chunk.
constexpr hsize_t kChunkElements = 4096;

// Access properties of every series dataset: no chunk cache; each flush
// writes each column's new rows in one piece, straight to their place in the
// file. Rows are only ever appended, so a cache would only hold them until
// the flush, a chunk per column: HDF5's default (1 MiB per dataset) kept
// filling with finished chunks, and the resident memory of a long run grew
// by ~1 MiB per column before it levelled off; a two-chunk cache still took
// 0.75 MiB in one step, in mid-run, when the series began its second chunk.
Handle append_access(const std::string& path) {
  Handle access(check(H5Pcreate(H5P_DATASET_ACCESS), path, "cannot create properties"),
                H5Pclose);
  check(H5Pset_chunk_cache(access.get(), 0, 0, 1.0), path, "cannot set the chunk cache");
  return access;
}

}  // namespace

SeriesFile::SeriesFile(const std::string& path, std::vector<SeriesColumn> columns,
                       const std::vector<std::pair<std::string, std::string>>& root_attributes)
    : path_(path), columns_(std::move(columns)) {
  if (columns_.empty()) throw std::invalid_argument(path_ + ": a series needs at least one column");
  silence_hdf5_errors();
  try {
    file_ = check(H5Fcreate(path_.c_str(), H5F_ACC_TRUNC, H5P_DEFAULT, H5P_DEFAULT), path_,
                  "cannot create file");
    for (const auto& [name, value] : root_attributes)
      write_string_attribute(file_, name, value, path_);

    Handle group(check(H5Gcreate2(file_, "series", H5P_DEFAULT, H5P_DEFAULT, H5P_DEFAULT), path_,
                       "cannot create group 'series'"),
                 H5Gclose);
    const hsize_t initial_size = 0;
    const hsize_t max_size = H5S_UNLIMITED;
    Handle space(check(H5Screate_simple(1, &initial_size, &max_size), path_,
                       "cannot create dataspace"),
                 H5Sclose);
    Handle properties(check(H5Pcreate(H5P_DATASET_CREATE), path_, "cannot create properties"),
                      H5Pclose);
    check(H5Pset_chunk(properties.get(), 1, &kChunkElements), path_, "cannot set chunk size");
    // Else, without a cache, HDF5 would still take each new chunk into
    // memory, to write it whole with fill values around the first rows. The
    // part of a chunk beyond the extent is never read (and a continued run's
    // rows overwrite it), so it needs no fill.
    check(H5Pset_fill_time(properties.get(), H5D_FILL_TIME_NEVER), path_,
          "cannot set the fill time");
    const Handle access = append_access(path_);

    for (const SeriesColumn& column : columns_) {
      const hid_t file_type = column.integer ? H5T_STD_I64LE : H5T_IEEE_F64LE;
      const hid_t dataset = check(H5Dcreate2(group.get(), column.name.c_str(), file_type,
                                             space.get(), H5P_DEFAULT, properties.get(),
                                             access.get()),
                                  path_, "cannot create dataset 'series/" + column.name + "'");
      datasets_.push_back(dataset);
      write_string_attribute(dataset, "unit", column.unit, path_);
      write_string_attribute(dataset, "description", column.description, path_);
    }
    // Make the empty but valid file visible at once, so that a run that dies
    // before its first flush still leaves a readable file with its config.
    check(H5Fflush(file_, H5F_SCOPE_LOCAL), path_, "cannot flush file");
  } catch (...) {
    close_all();
    throw;
  }
}

SeriesFile::SeriesFile(Reopen, const std::string& path, std::vector<SeriesColumn> columns,
                       std::int64_t keep_rows)
    : path_(path), columns_(std::move(columns)) {
  silence_hdf5_errors();
  try {
    file_ = check(H5Fopen(path_.c_str(), H5F_ACC_RDWR, H5P_DEFAULT), path_,
                  "cannot reopen the series to continue it");
    const auto keep = static_cast<hsize_t>(keep_rows);
    const Handle access = append_access(path_);
    for (const SeriesColumn& column : columns_) {
      const std::string name = "series/" + column.name;
      const hid_t dataset = check(H5Dopen2(file_, name.c_str(), access.get()), path_,
                                  "cannot open dataset '" + name + "'");
      datasets_.push_back(dataset);
      Handle space(check(H5Dget_space(dataset), path_, "cannot read '" + name + "'"), H5Sclose);
      const hssize_t rows = H5Sget_simple_extent_npoints(space.get());
      if (rows < keep_rows)
        throw std::runtime_error(fmt::format(
            "{}: '{}' has {} rows, the checkpoint expects at least {}: the results file is "
            "older than the checkpoint",
            path_, name, rows, keep_rows));
      check(H5Dset_extent(dataset, &keep), path_, "cannot truncate '" + name + "'");
    }
    rows_on_disk_ = keep_rows;
    check(H5Fflush(file_, H5F_SCOPE_LOCAL), path_, "cannot flush file");
  } catch (...) {
    close_all();
    throw;
  }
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
  close_all();
}

void SeriesFile::close_all() noexcept {
  for (const hid_t dataset : datasets_) H5Dclose(dataset);
  datasets_.clear();
  if (file_ >= 0) H5Fclose(file_);
  file_ = -1;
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
  if (file_ < 0) return;
  flush_failed_ = true;  // until the flush below gets through
  const std::int64_t rows = pending_rows();
  if (rows > 0) {
    const auto start = static_cast<hsize_t>(rows_on_disk_);
    const auto count = static_cast<hsize_t>(rows);
    const hsize_t new_size = start + count;
    Handle memory_space(check(H5Screate_simple(1, &count, nullptr), path_,
                              "cannot create dataspace"),
                        H5Sclose);
    std::vector<double> doubles(count);
    std::vector<std::int64_t> integers(count);
    for (std::size_t c = 0; c < columns_.size(); ++c) {
      const std::string operation = "cannot write dataset 'series/" + columns_[c].name + "'";
      const hid_t dataset = datasets_[c];
      check(H5Dset_extent(dataset, &new_size), path_, operation);
      Handle file_space(check(H5Dget_space(dataset), path_, operation), H5Sclose);
      check(H5Sselect_hyperslab(file_space.get(), H5S_SELECT_SET, &start, nullptr, &count,
                                nullptr),
            path_, operation);
      // The buffer is row-major; each dataset wants one contiguous column.
      const void* buffer = nullptr;
      hid_t memory_type = H5T_NATIVE_DOUBLE;
      if (columns_[c].integer) {
        for (std::size_t r = 0; r < count; ++r)
          integers[r] = static_cast<std::int64_t>(pending_[r * columns_.size() + c]);
        buffer = integers.data();
        memory_type = H5T_NATIVE_INT64;
      } else {
        for (std::size_t r = 0; r < count; ++r) doubles[r] = pending_[r * columns_.size() + c];
        buffer = doubles.data();
      }
      check(H5Dwrite(dataset, memory_type, memory_space.get(), file_space.get(), H5P_DEFAULT,
                     buffer),
            path_, operation);
    }
    // Only now are all columns the same length again. On a throw above the
    // rows stay pending and a later flush rewrites them at the same offset.
    rows_on_disk_ += rows;
    pending_.clear();
  }
  check(H5Fflush(file_, H5F_SCOPE_LOCAL), path_, "cannot flush file");
  flush_failed_ = false;
}

std::vector<double> read_series_column(const std::string& path, const std::string& name) {
  silence_hdf5_errors();
  Handle file(check(H5Fopen(path.c_str(), H5F_ACC_RDONLY, H5P_DEFAULT), path,
                    "cannot open file"),
              H5Fclose);
  const std::string dataset_name = "series/" + name;
  const std::string operation = "cannot read dataset '" + dataset_name + "'";
  Handle dataset(check(H5Dopen2(file.get(), dataset_name.c_str(), H5P_DEFAULT), path, operation),
                 H5Dclose);
  Handle space(check(H5Dget_space(dataset.get()), path, operation), H5Sclose);
  const hssize_t size = check(H5Sget_simple_extent_npoints(space.get()), path, operation);
  std::vector<double> values(static_cast<std::size_t>(size));
  // HDF5 converts int64 columns to double in the read.
  if (size > 0)
    check(H5Dread(dataset.get(), H5T_NATIVE_DOUBLE, H5S_ALL, H5S_ALL, H5P_DEFAULT, values.data()),
          path, operation);
  return values;
}

std::string read_root_attribute(const std::string& path, const std::string& name) {
  silence_hdf5_errors();
  Handle file(check(H5Fopen(path.c_str(), H5F_ACC_RDONLY, H5P_DEFAULT), path,
                    "cannot open file"),
              H5Fclose);
  const std::string operation = "cannot read root attribute '" + name + "'";
  Handle attribute(check(H5Aopen(file.get(), name.c_str(), H5P_DEFAULT), path, operation),
                   H5Aclose);
  Handle stored_type(check(H5Aget_type(attribute.get()), path, operation), H5Tclose);
  if (H5Tget_class(stored_type.get()) != H5T_STRING)
    throw std::runtime_error(path + ": root attribute '" + name + "' is not a string");

  if (H5Tis_variable_str(stored_type.get()) > 0) {
    Handle type = utf8_string_type();
    char* text = nullptr;
    check(H5Aread(attribute.get(), type.get(), &text), path, operation);
    std::string value = text != nullptr ? text : "";
    H5free_memory(text);
    return value;
  }
  // Fixed-length strings (written by other tools) may be NUL-padded.
  std::string value(H5Tget_size(stored_type.get()), '\0');
  check(H5Aread(attribute.get(), stored_type.get(), value.data()), path, operation);
  value.resize(value.find('\0') == std::string::npos ? value.size() : value.find('\0'));
  return value;
}

}  // namespace vt
