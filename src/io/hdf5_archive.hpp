// The one thin layer over the HDF5 C API that every output file goes through
// (results, snapshots, sweep tables, checkpoints): files and groups as
// handles closed on every path out of a scope, named arrays with their unit
// and description, scalar and string attributes, growing columns, and the
// storage choices (chunks, filters, fill values, caches) in one place.
// Every failure throws std::runtime_error naming the file and the object.
// Internal: not part of the public headers.
#pragma once

#include <hdf5.h>

#include <cstdint>
#include <span>
#include <string>
#include <utility>
#include <vector>

namespace vt::h5 {

// The innermost message of HDF5's error stack, which says more than the API
// function that failed; the stack is cleared.
std::string hdf5_reason();

[[noreturn]] void fail(const std::string& path, const std::string& operation);

// HDF5 returns a negative id or status on failure.
template <typename T>
T check(T result, const std::string& path, const std::string& operation) {
  if (result < 0) fail(path, operation);
  return result;
}

// We report errors ourselves, with the path; HDF5's own printout to stderr
// would only duplicate them.
void silence_errors();

// An HDF5 object, closed when the handle goes out of scope.
class Handle {
 public:
  Handle() = default;
  Handle(hid_t id, herr_t (*closer)(hid_t)) : id_(id), close_(closer) {}
  ~Handle() { reset(); }
  Handle(Handle&& other) noexcept
      : id_(std::exchange(other.id_, -1)), close_(other.close_) {}
  Handle& operator=(Handle&& other) noexcept {
    if (this != &other) {
      reset();
      id_ = std::exchange(other.id_, -1);
      close_ = other.close_;
    }
    return *this;
  }
  Handle(const Handle&) = delete;
  Handle& operator=(const Handle&) = delete;
  hid_t get() const { return id_; }
  // Closes now and reports whether that worked (a file's close writes).
  herr_t close() { return id_ >= 0 ? close_(std::exchange(id_, -1)) : 0; }

 private:
  void reset() {
    if (id_ >= 0) close_(id_);
    id_ = -1;
  }
  hid_t id_ = -1;
  herr_t (*close_)(hid_t) = nullptr;
};

// The element types the files hold, and their HDF5 types in the file
// (little-endian, fixed) and in memory.
template <class T> struct Element;
template <> struct Element<double> {
  static hid_t file() { return H5T_IEEE_F64LE; }
  static hid_t memory() { return H5T_NATIVE_DOUBLE; }
};
template <> struct Element<std::int64_t> {
  static hid_t file() { return H5T_STD_I64LE; }
  static hid_t memory() { return H5T_NATIVE_INT64; }
};
template <> struct Element<std::int32_t> {
  static hid_t file() { return H5T_STD_I32LE; }
  static hid_t memory() { return H5T_NATIVE_INT32; }
};
template <> struct Element<std::int8_t> {
  static hid_t file() { return H5T_STD_I8LE; }
  static hid_t memory() { return H5T_NATIVE_INT8; }
};

// What a dataset means, as two string attributes that h5py shows.
struct Meta {
  std::string unit;
  std::string description;
};

// A group of a file (its root included): the place where arrays and
// attributes are named. Does not own the file.
class Group {
 public:
  Group(hid_t id, std::string path) : id_(id), path_(std::move(path)) {}
  hid_t id() const { return id_; }
  const std::string& path() const { return path_; }

  // Groups below this one; `create` makes missing parents too.
  class Owned;
  Owned create_group(const std::string& name) const;
  Owned open_group(const std::string& name) const;
  bool has(const std::string& name) const;
  void remove(const std::string& name) const;
  std::vector<std::string> members() const;  // in name order

  // A dataset of `values` with the given shape (default: 1-D), written whole
  // and contiguous; parents of `name` are created. With a `meta`, its unit
  // and description are attached.
  template <class T>
  void write(const std::string& name, std::span<const T> values,
             std::vector<hsize_t> shape = {}, const Meta* meta = nullptr) const;
  template <class T>
  void write(const std::string& name, const std::vector<T>& values, const Meta* meta = nullptr) const {
    write(name, std::span<const T>(values), {}, meta);
  }
  // A 1-D dataset of variable-length UTF-8 strings (h5py reads it as str).
  void write_strings(const std::string& name, const std::vector<std::string>& values,
                     const Meta* meta = nullptr) const;
  // n copies of `value` as the dataset's fill value, written by HDF5 as it
  // allocates the dataset: no copy of the n values in memory.
  void write_filled(const std::string& name, std::size_t n, double value) const;

  // The dimensions of a dataset, and its values read whole. Throws when the
  // dataset is missing or its type class differs from T's.
  std::vector<hsize_t> dims(const std::string& name) const;
  template <class T> std::vector<T> read(const std::string& name) const;
  // The same into a buffer of exactly the dataset's size.
  template <class T> void read_into(const std::string& name, std::span<T> out) const;
  // Whether the stored file type is exactly T's (a checkpoint's check).
  template <class T> bool stored_as(const std::string& name) const;

  void set_attribute(const std::string& name, const std::string& value) const;
  void set_attribute(const std::string& name, std::int64_t value) const;
  void set_attribute(const std::string& name, double value) const;
  std::string string_attribute(const std::string& name) const;
  std::int64_t int_attribute(const std::string& name) const;
  double double_attribute(const std::string& name) const;

 private:
  hid_t id_;
  std::string path_;
};

// A group that closes itself.
class Group::Owned : public Group {
 public:
  Owned(Handle handle, std::string path) : Group(handle.get(), std::move(path)), handle_(std::move(handle)) {}

 private:
  Handle handle_;
};

struct FileOptions {
  // Bytes reserved at the start of the file, ignored by HDF5 (checkpoints
  // keep their sealed header there).
  hsize_t user_block = 0;
  // Without HDF5's data sieve buffer. HDF5 sizes a contiguous dataset's
  // sieve buffer to the dataset (up to 64 KiB) and, on close, keeps it on a
  // free list of blocks of exactly that size that is never handed back to
  // malloc: a file of many datasets whose sizes change from one write to the
  // next (checkpoints, snapshot frames) leaves one more block behind each
  // time a size is new, and a long run's memory creeps. Each dataset here is
  // written or read whole, for which the buffer saves nothing.
  bool unsieved = true;
};

// An open file: its root group, closed with the handle.
class File : public Group {
 public:
  static File create(const std::string& path, const FileOptions& options = {});  // truncates
  // `operation` says what failed when the file cannot be opened.
  static File open(const std::string& path, bool writable, const FileOptions& options = {},
                   const std::string& operation = "cannot open file");
  // Writes what HDF5 holds in memory; a full disk shows here (or at close).
  void flush() const;
  // Closes now, throwing when the close fails (it writes the metadata).
  void close();

 private:
  File(Handle handle, std::string path) : Group(handle.get(), std::move(path)), handle_(std::move(handle)) {}
  Handle handle_;
};

// A 1-D dataset that grows by rows appended at its end (a series column):
// chunked, unlimited, never filled, without a chunk cache so that each
// write goes straight to its place in the file.
class Column {
 public:
  static Column create(const Group& group, const std::string& name, bool integer, const Meta& meta);
  static Column open(const Group& group, const std::string& name, bool integer);
  std::int64_t rows() const;
  void resize(std::int64_t rows) const;
  // Rows [first, first + values.size()); the column grows to hold them.
  // Integer columns take exact integers (the caller checks).
  void write(std::int64_t first, std::span<const double> values) const;

 private:
  Column(Handle dataset, std::string path, std::string name, bool integer)
      : dataset_(std::move(dataset)), path_(std::move(path)), name_(std::move(name)), integer_(integer) {}
  Handle dataset_;
  std::string path_, name_;
  bool integer_;
};

}  // namespace vt::h5
