#include "vibrotriax/series_file.hpp"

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

// The header stores HDF5 handles as int64 so that it need not include hdf5.h.
static_assert(std::is_same_v<hid_t, std::int64_t>, "hid_t must be 64-bit (HDF5 >= 1.10)");

namespace {

// Enough rows to amortise the cost of extending every dataset, few enough
// that a crash loses only seconds of a run.
constexpr std::int64_t kAutoFlushRows = 1024;
// 32 KiB of float64 per chunk: large enough for fast sequential reads, small
// enough that a short run does not waste much space on a half-empty chunk.
constexpr hsize_t kChunkElements = 4096;

// The innermost message of HDF5's error stack (e.g. "unable to open file:
// ... errno = 2"), which says more than the API function that failed.
std::string hdf5_reason() {
  std::string reason;
  auto innermost = [](unsigned n, const H5E_error2_t* error, void* out) -> herr_t {
    if (n == 0 && error->desc != nullptr) *static_cast<std::string*>(out) = error->desc;
    return 0;
  };
  H5Ewalk2(H5E_DEFAULT, H5E_WALK_UPWARD, innermost, &reason);
  H5Eclear2(H5E_DEFAULT);
  return reason;
}

[[noreturn]] void fail(const std::string& path, const std::string& operation) {
  std::string message = path + ": " + operation;
  const std::string reason = hdf5_reason();
  if (!reason.empty()) message += " (HDF5: " + reason + ")";
  throw std::runtime_error(message);
}

// HDF5 returns a negative id or status on failure.
template <typename T>
T check(T result, const std::string& path, const std::string& operation) {
  if (result < 0) fail(path, operation);
  return result;
}

// Closes a temporary HDF5 object on every path out of a scope, including throws.
class Handle {
 public:
  Handle(hid_t id, herr_t (*close)(hid_t)) : id_(id), close_(close) {}
  ~Handle() {
    if (id_ >= 0) close_(id_);
  }
  Handle(Handle&& other) noexcept : id_(std::exchange(other.id_, -1)), close_(other.close_) {}
  Handle(const Handle&) = delete;
  Handle& operator=(const Handle&) = delete;
  Handle& operator=(Handle&&) = delete;
  hid_t get() const { return id_; }

 private:
  hid_t id_;
  herr_t (*close_)(hid_t);
};

// We report errors ourselves, with the path; HDF5's own printout to stderr
// would only duplicate them (and show up for expected failures in tests).
void silence_hdf5_errors() { H5Eset_auto2(H5E_DEFAULT, nullptr, nullptr); }

// Variable-length UTF-8: h5py reads it as `str`, and the text lives in the
// global heap, so a long config does not hit the 64 KiB object-header limit.
Handle utf8_string_type() {
  Handle type(H5Tcopy(H5T_C_S1), H5Tclose);
  if (type.get() < 0 || H5Tset_size(type.get(), H5T_VARIABLE) < 0 ||
      H5Tset_cset(type.get(), H5T_CSET_UTF8) < 0)
    fail("<memory>", "cannot create string type");
  return type;
}

void write_string_attribute(hid_t object, const std::string& name, const std::string& value,
                            const std::string& path) {
  const std::string operation = "cannot write attribute '" + name + "'";
  Handle type = utf8_string_type();
  Handle space(check(H5Screate(H5S_SCALAR), path, operation), H5Sclose);
  Handle attribute(check(H5Acreate2(object, name.c_str(), type.get(), space.get(), H5P_DEFAULT,
                                    H5P_DEFAULT),
                         path, operation),
                   H5Aclose);
  const char* text = value.c_str();
  check(H5Awrite(attribute.get(), type.get(), &text), path, operation);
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

    for (const SeriesColumn& column : columns_) {
      const hid_t file_type = column.integer ? H5T_STD_I64LE : H5T_IEEE_F64LE;
      const hid_t dataset = check(H5Dcreate2(group.get(), column.name.c_str(), file_type,
                                             space.get(), H5P_DEFAULT, properties.get(),
                                             H5P_DEFAULT),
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

SeriesFile::~SeriesFile() {
  try {
    flush();
  } catch (const std::exception& error) {
    // A destructor must not throw; say at least that samples were lost.
    std::fprintf(stderr, "vibrotriax: %s\n", error.what());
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
