// Small RAII and error helpers over the HDF5 C API, shared by the output
// files (series, checkpoints). Internal: not part of the public headers.
#pragma once

#include <hdf5.h>

#include <stdexcept>
#include <string>
#include <utility>

namespace vt::hdf5 {

// The innermost message of HDF5's error stack (e.g. "unable to open file:
// ... errno = 2"), which says more than the API function that failed.
inline std::string hdf5_reason() {
  std::string reason;
  auto innermost = [](unsigned n, const H5E_error2_t* error, void* out) -> herr_t {
    if (n == 0 && error->desc != nullptr) *static_cast<std::string*>(out) = error->desc;
    return 0;
  };
  H5Ewalk2(H5E_DEFAULT, H5E_WALK_UPWARD, innermost, &reason);
  H5Eclear2(H5E_DEFAULT);
  return reason;
}

[[noreturn]] inline void fail(const std::string& path, const std::string& operation) {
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
inline void silence_hdf5_errors() { H5Eset_auto2(H5E_DEFAULT, nullptr, nullptr); }

// File access properties without HDF5's data sieve buffer. HDF5 sizes a
// contiguous dataset's sieve buffer to the dataset (up to 64 KiB) and, on
// close, keeps it on a free list of blocks of exactly that size, reused only
// for another buffer of the same size and never handed back to malloc. A
// file of many datasets whose sizes change from one write to the next (a
// checkpoint's contact arrays) so leaves one more block behind each time a
// size is new: a long run's resident memory crept up by ~7 KiB per such
// checkpoint. Each dataset here is written or read whole, in one piece, for
// which the sieve buffer saves nothing: without it, the data goes straight
// to the file.
inline Handle unsieved_file_access(const std::string& path) {
  Handle access(check(H5Pcreate(H5P_FILE_ACCESS), path, "cannot create properties"), H5Pclose);
  check(H5Pset_sieve_buf_size(access.get(), 0), path, "cannot set the sieve buffer size");
  return access;
}

// Variable-length UTF-8: h5py reads it as `str`, and the text lives in the
// global heap, so a long config does not hit the 64 KiB object-header limit.
inline Handle utf8_string_type() {
  Handle type(H5Tcopy(H5T_C_S1), H5Tclose);
  if (type.get() < 0 || H5Tset_size(type.get(), H5T_VARIABLE) < 0 ||
      H5Tset_cset(type.get(), H5T_CSET_UTF8) < 0)
    fail("<memory>", "cannot create string type");
  return type;
}

inline void write_string_attribute(hid_t object, const std::string& name, const std::string& value,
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

}  // namespace vt::hdf5
