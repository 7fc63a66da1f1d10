#include "io/hdf5_archive.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <stdexcept>

namespace vt::h5 {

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

void fail(const std::string& path, const std::string& operation) {
  std::string message = path + ": " + operation;
  const std::string reason = hdf5_reason();
  if (!reason.empty()) message += " (HDF5: " + reason + ")";
  throw std::runtime_error(message);
}

void silence_errors() { H5Eset_auto2(H5E_DEFAULT, nullptr, nullptr); }

namespace {

Handle properties(hid_t kind, const std::string& path) {
  return Handle(check(H5Pcreate(kind), path, "cannot create properties"), H5Pclose);
}

// Variable-length UTF-8: h5py reads it as `str`, and the text lives in the
// global heap, so a long config does not hit the 64 KiB object-header limit.
Handle utf8_string_type() {
  Handle type(H5Tcopy(H5T_C_S1), H5Tclose);
  if (type.get() < 0 || H5Tset_size(type.get(), H5T_VARIABLE) < 0 ||
      H5Tset_cset(type.get(), H5T_CSET_UTF8) < 0)
    fail("<memory>", "cannot create string type");
  return type;
}

// Creating "a/b/c" makes the groups a and a/b as needed.
Handle parents_created(const std::string& path) {
  Handle link = properties(H5P_LINK_CREATE, path);
  check(H5Pset_create_intermediate_group(link.get(), 1), path, "cannot create properties");
  return link;
}

Handle open_dataset(hid_t group, const std::string& name, const std::string& path) {
  return Handle(check(H5Dopen2(group, name.c_str(), H5P_DEFAULT), path,
                      "cannot open dataset '" + name + "'"),
                H5Dclose);
}

template <class T>
void write_attribute(hid_t object, const std::string& name, const T& value,
                     const std::string& path) {
  const std::string operation = "cannot write attribute '" + name + "'";
  Handle space(check(H5Screate(H5S_SCALAR), path, operation), H5Sclose);
  Handle attribute(check(H5Acreate2(object, name.c_str(), Element<T>::file(), space.get(),
                                    H5P_DEFAULT, H5P_DEFAULT),
                         path, operation),
                   H5Aclose);
  check(H5Awrite(attribute.get(), Element<T>::memory(), &value), path, operation);
}

template <class T>
T read_attribute(hid_t object, const std::string& name, const std::string& path) {
  const std::string operation = "cannot read attribute '" + name + "'";
  Handle attribute(check(H5Aopen(object, name.c_str(), H5P_DEFAULT), path, operation), H5Aclose);
  T value{};
  check(H5Aread(attribute.get(), Element<T>::memory(), &value), path, operation);
  return value;
}

}  // namespace

Group::Owned Group::create_group(const std::string& name) const {
  const Handle link = parents_created(path_);
  return {Handle(check(H5Gcreate2(id_, name.c_str(), link.get(), H5P_DEFAULT, H5P_DEFAULT), path_,
                       "cannot create group '" + name + "'"),
                 H5Gclose),
          path_};
}

Group::Owned Group::open_group(const std::string& name) const {
  return {Handle(check(H5Gopen2(id_, name.c_str(), H5P_DEFAULT), path_,
                       "cannot open group '" + name + "'"),
                 H5Gclose),
          path_};
}

bool Group::has(const std::string& name) const {
  // H5Lexists fails, rather than says no, when a parent is missing: each
  // level of "a/b/c" in turn.
  for (std::size_t end = name.find('/', 1); ; end = name.find('/', end + 1)) {
    const std::string prefix = name.substr(0, end);
    if (H5Lexists(id_, prefix.c_str(), H5P_DEFAULT) <= 0) {
      H5Eclear2(H5E_DEFAULT);
      return false;
    }
    if (end == std::string::npos) return true;
  }
}

void Group::remove(const std::string& name) const {
  check(H5Ldelete(id_, name.c_str(), H5P_DEFAULT), path_, "cannot delete '" + name + "'");
}

std::vector<std::string> Group::members() const {
  H5G_info_t info;
  check(H5Gget_info(id_, &info), path_, "cannot list a group");
  std::vector<std::string> names;
  for (hsize_t i = 0; i < info.nlinks; ++i) {
    const ssize_t size = check(H5Lget_name_by_idx(id_, ".", H5_INDEX_NAME, H5_ITER_INC, i, nullptr,
                                                  0, H5P_DEFAULT),
                               path_, "cannot list a group");
    std::string name(static_cast<std::size_t>(size) + 1, '\0');
    check(H5Lget_name_by_idx(id_, ".", H5_INDEX_NAME, H5_ITER_INC, i, name.data(), name.size(),
                             H5P_DEFAULT),
          path_, "cannot list a group");
    name.resize(static_cast<std::size_t>(size));
    names.push_back(std::move(name));
  }
  return names;
}

template <class T>
void Group::write(const std::string& name, std::span<const T> values, std::vector<hsize_t> shape,
                  const Meta* meta) const {
  const std::string operation = "cannot write '" + name + "'";
  if (shape.empty()) shape = {values.size()};
  Handle space(check(H5Screate_simple(static_cast<int>(shape.size()), shape.data(), nullptr), path_,
                     operation),
               H5Sclose);
  const Handle link = parents_created(path_);
  Handle dataset(check(H5Dcreate2(id_, name.c_str(), Element<T>::file(), space.get(), link.get(),
                                  H5P_DEFAULT, H5P_DEFAULT),
                       path_, operation),
                 H5Dclose);
  if (!values.empty())
    check(H5Dwrite(dataset.get(), Element<T>::memory(), H5S_ALL, H5S_ALL, H5P_DEFAULT,
                   values.data()),
          path_, operation);
  if (meta != nullptr) {
    const Group written(dataset.get(), path_);
    written.set_attribute("unit", meta->unit);
    written.set_attribute("description", meta->description);
  }
}

void Group::write_strings(const std::string& name, const std::vector<std::string>& values,
                          const Meta* meta) const {
  const std::string operation = "cannot write '" + name + "'";
  const hsize_t size = values.size();
  Handle space(check(H5Screate_simple(1, &size, nullptr), path_, operation), H5Sclose);
  const Handle type = utf8_string_type();
  const Handle link = parents_created(path_);
  Handle dataset(check(H5Dcreate2(id_, name.c_str(), type.get(), space.get(), link.get(),
                                  H5P_DEFAULT, H5P_DEFAULT),
                       path_, operation),
                 H5Dclose);
  std::vector<const char*> text;
  text.reserve(values.size());
  for (const std::string& v : values) text.push_back(v.c_str());
  if (!text.empty())
    check(H5Dwrite(dataset.get(), type.get(), H5S_ALL, H5S_ALL, H5P_DEFAULT, text.data()), path_,
          operation);
  if (meta != nullptr) {
    const Group written(dataset.get(), path_);
    written.set_attribute("unit", meta->unit);
    written.set_attribute("description", meta->description);
  }
}

void Group::write_filled(const std::string& name, std::size_t n, double value) const {
  const std::string operation = "cannot write '" + name + "'";
  const hsize_t size = n;
  Handle space(check(H5Screate_simple(1, &size, nullptr), path_, operation), H5Sclose);
  Handle create = properties(H5P_DATASET_CREATE, path_);
  check(H5Pset_fill_value(create.get(), H5T_NATIVE_DOUBLE, &value), path_, operation);
  check(H5Pset_alloc_time(create.get(), H5D_ALLOC_TIME_EARLY), path_, operation);
  check(H5Pset_fill_time(create.get(), H5D_FILL_TIME_ALLOC), path_, operation);
  const Handle link = parents_created(path_);
  Handle(check(H5Dcreate2(id_, name.c_str(), H5T_IEEE_F64LE, space.get(), link.get(), create.get(),
                          H5P_DEFAULT),
               path_, operation),
         H5Dclose);
}

std::vector<hsize_t> Group::dims(const std::string& name) const {
  const Handle dataset = open_dataset(id_, name, path_);
  Handle space(check(H5Dget_space(dataset.get()), path_, "cannot read '" + name + "'"), H5Sclose);
  const int rank = check(H5Sget_simple_extent_ndims(space.get()), path_, "cannot read '" + name + "'");
  std::vector<hsize_t> dims(static_cast<std::size_t>(rank));
  check(H5Sget_simple_extent_dims(space.get(), dims.data(), nullptr), path_,
        "cannot read '" + name + "'");
  return dims;
}

template <class T> bool Group::stored_as(const std::string& name) const {
  const Handle dataset = open_dataset(id_, name, path_);
  Handle type(H5Dget_type(dataset.get()), H5Tclose);
  return type.get() >= 0 && H5Tequal(type.get(), Element<T>::file()) > 0;
}

template <class T> void Group::read_into(const std::string& name, std::span<T> out) const {
  const std::string operation = "cannot read '" + name + "'";
  const Handle dataset = open_dataset(id_, name, path_);
  Handle space(check(H5Dget_space(dataset.get()), path_, operation), H5Sclose);
  const hssize_t n = check(H5Sget_simple_extent_npoints(space.get()), path_, operation);
  if (static_cast<std::size_t>(n) != out.size())
    throw std::runtime_error(fmt::format("{}: '{}' holds {} values, not {}", path_, name, n,
                                         out.size()));
  if (n > 0)
    check(H5Dread(dataset.get(), Element<T>::memory(), H5S_ALL, H5S_ALL, H5P_DEFAULT, out.data()),
          path_, operation);
}

template <class T> std::vector<T> Group::read(const std::string& name) const {
  std::size_t n = 1;
  for (const hsize_t d : dims(name)) n *= d;
  std::vector<T> values(n);
  read_into(name, std::span<T>(values));
  return values;
}

void Group::set_attribute(const std::string& name, const std::string& value) const {
  const std::string operation = "cannot write attribute '" + name + "'";
  const Handle type = utf8_string_type();
  Handle space(check(H5Screate(H5S_SCALAR), path_, operation), H5Sclose);
  Handle attribute(check(H5Acreate2(id_, name.c_str(), type.get(), space.get(), H5P_DEFAULT,
                                    H5P_DEFAULT),
                         path_, operation),
                   H5Aclose);
  const char* text = value.c_str();
  check(H5Awrite(attribute.get(), type.get(), &text), path_, operation);
}

void Group::set_attribute(const std::string& name, std::int64_t value) const {
  write_attribute(id_, name, value, path_);
}

void Group::set_attribute(const std::string& name, double value) const {
  write_attribute(id_, name, value, path_);
}

std::int64_t Group::int_attribute(const std::string& name) const {
  return read_attribute<std::int64_t>(id_, name, path_);
}

double Group::double_attribute(const std::string& name) const {
  return read_attribute<double>(id_, name, path_);
}

std::string Group::string_attribute(const std::string& name) const {
  const std::string operation = "cannot read attribute '" + name + "'";
  Handle attribute(check(H5Aopen(id_, name.c_str(), H5P_DEFAULT), path_, operation), H5Aclose);
  Handle stored(check(H5Aget_type(attribute.get()), path_, operation), H5Tclose);
  if (H5Tget_class(stored.get()) != H5T_STRING)
    throw std::runtime_error(path_ + ": attribute '" + name + "' is not a string");
  if (H5Tis_variable_str(stored.get()) > 0) {
    const Handle type = utf8_string_type();
    char* text = nullptr;
    check(H5Aread(attribute.get(), type.get(), &text), path_, operation);
    std::string value = text != nullptr ? text : "";
    H5free_memory(text);
    return value;
  }
  // Fixed-length strings (written by other tools) may be NUL-padded.
  std::string value(H5Tget_size(stored.get()), '\0');
  check(H5Aread(attribute.get(), stored.get(), value.data()), path_, operation);
  value.resize(std::min(value.size(), value.find('\0')));
  return value;
}

template void Group::write(const std::string&, std::span<const double>, std::vector<hsize_t>,
                           const Meta*) const;
template void Group::write(const std::string&, std::span<const std::int64_t>,
                           std::vector<hsize_t>, const Meta*) const;
template void Group::write(const std::string&, std::span<const std::int32_t>,
                           std::vector<hsize_t>, const Meta*) const;
template void Group::write(const std::string&, std::span<const std::int8_t>,
                           std::vector<hsize_t>, const Meta*) const;
template std::vector<double> Group::read(const std::string&) const;
template std::vector<std::int64_t> Group::read(const std::string&) const;
template std::vector<std::int32_t> Group::read(const std::string&) const;
template std::vector<std::int8_t> Group::read(const std::string&) const;
template void Group::read_into(const std::string&, std::span<double>) const;
template void Group::read_into(const std::string&, std::span<std::int64_t>) const;
template void Group::read_into(const std::string&, std::span<std::int32_t>) const;
template void Group::read_into(const std::string&, std::span<std::int8_t>) const;
template bool Group::stored_as<double>(const std::string&) const;
template bool Group::stored_as<std::int64_t>(const std::string&) const;
template bool Group::stored_as<std::int32_t>(const std::string&) const;
template bool Group::stored_as<std::int8_t>(const std::string&) const;

namespace {

Handle file_access(const std::string& path, const FileOptions& options) {
  Handle access = properties(H5P_FILE_ACCESS, path);
  if (options.unsieved)
    check(H5Pset_sieve_buf_size(access.get(), 0), path, "cannot set the sieve buffer size");
  return access;
}

}  // namespace

File File::create(const std::string& path, const FileOptions& options) {
  silence_errors();
  Handle create = properties(H5P_FILE_CREATE, path);
  if (options.user_block > 0)
    check(H5Pset_userblock(create.get(), options.user_block), path, "cannot set the user block");
  const Handle access = file_access(path, options);
  return File(Handle(check(H5Fcreate(path.c_str(), H5F_ACC_TRUNC, create.get(), access.get()),
                           path, "cannot create file"),
                     H5Fclose),
              path);
}

File File::open(const std::string& path, bool writable, const FileOptions& options,
                const std::string& operation) {
  silence_errors();
  const Handle access = file_access(path, options);
  return File(Handle(check(H5Fopen(path.c_str(), writable ? H5F_ACC_RDWR : H5F_ACC_RDONLY,
                                   access.get()),
                           path, operation),
                     H5Fclose),
              path);
}

void File::flush() const {
  check(H5Fflush(handle_.get(), H5F_SCOPE_LOCAL), path(), "cannot flush file");
}

void File::close() { check(handle_.close(), path(), "cannot close file"); }

namespace {

// 8 KiB of float64 per chunk: large enough for fast sequential reads, small
// enough that a short run of some 60 columns does not take megabytes of
// half-empty chunks.
constexpr hsize_t kColumnChunk = 1024;

// No chunk cache: each flush writes each column's new rows in one piece,
// straight to their place in the file. Rows are only ever appended, so a
// cache would only hold them until the flush, a chunk per column: HDF5's
// default (1 MiB per dataset) kept filling with finished chunks, and a long
// run's resident memory grew by ~1 MiB per column before it levelled off.
Handle column_access(const std::string& path) {
  Handle access = properties(H5P_DATASET_ACCESS, path);
  check(H5Pset_chunk_cache(access.get(), 0, 0, 1.0), path, "cannot set the chunk cache");
  return access;
}

}  // namespace

Column Column::create(const Group& group, const std::string& name, bool integer, const Meta& meta) {
  const std::string& path = group.path();
  const std::string operation = "cannot create dataset '" + name + "'";
  const hsize_t initial = 0, unlimited = H5S_UNLIMITED;
  Handle space(check(H5Screate_simple(1, &initial, &unlimited), path, operation), H5Sclose);
  Handle create = properties(H5P_DATASET_CREATE, path);
  check(H5Pset_chunk(create.get(), 1, &kColumnChunk), path, operation);
  // Else, without a cache, HDF5 would still take each new chunk into memory
  // to write it whole with fill values around the first rows. The part of a
  // chunk beyond the extent is never read (and a continued run's rows
  // overwrite it), so it needs no fill.
  check(H5Pset_fill_time(create.get(), H5D_FILL_TIME_NEVER), path, operation);
  // A checksum per chunk: HDF5 keeps none of raw data otherwise, and a torn
  // or damaged chunk would read back as numbers. With it, reading fails.
  check(H5Pset_fletcher32(create.get()), path, operation);
  const Handle access = column_access(path);
  Handle dataset(check(H5Dcreate2(group.id(), name.c_str(),
                                  integer ? H5T_STD_I64LE : H5T_IEEE_F64LE, space.get(),
                                  H5P_DEFAULT, create.get(), access.get()),
                       path, operation),
                 H5Dclose);
  const Group attributes(dataset.get(), path);
  attributes.set_attribute("unit", meta.unit);
  attributes.set_attribute("description", meta.description);
  return Column(std::move(dataset), path, name, integer);
}

Column Column::open(const Group& group, const std::string& name, bool integer) {
  const Handle access = column_access(group.path());
  return Column(Handle(check(H5Dopen2(group.id(), name.c_str(), access.get()), group.path(),
                             "cannot open dataset '" + name + "'"),
                       H5Dclose),
                group.path(), name, integer);
}

std::int64_t Column::rows() const {
  Handle space(check(H5Dget_space(dataset_.get()), path_, "cannot read '" + name_ + "'"),
               H5Sclose);
  return check(H5Sget_simple_extent_npoints(space.get()), path_, "cannot read '" + name_ + "'");
}

void Column::resize(std::int64_t rows) const {
  const auto size = static_cast<hsize_t>(rows);
  check(H5Dset_extent(dataset_.get(), &size), path_, "cannot resize '" + name_ + "'");
}

void Column::write(std::int64_t first, std::span<const double> values) const {
  const std::string operation = "cannot write dataset '" + name_ + "'";
  const auto start = static_cast<hsize_t>(first);
  const hsize_t count = values.size();
  resize(first + static_cast<std::int64_t>(count));
  Handle memory(check(H5Screate_simple(1, &count, nullptr), path_, operation), H5Sclose);
  Handle file_space(check(H5Dget_space(dataset_.get()), path_, operation), H5Sclose);
  check(H5Sselect_hyperslab(file_space.get(), H5S_SELECT_SET, &start, nullptr, &count, nullptr),
        path_, operation);
  if (integer_) {
    std::vector<std::int64_t> integers(values.size());
    for (std::size_t r = 0; r < values.size(); ++r)
      integers[r] = static_cast<std::int64_t>(values[r]);
    check(H5Dwrite(dataset_.get(), H5T_NATIVE_INT64, memory.get(), file_space.get(), H5P_DEFAULT,
                   integers.data()),
          path_, operation);
  } else {
    check(H5Dwrite(dataset_.get(), H5T_NATIVE_DOUBLE, memory.get(), file_space.get(), H5P_DEFAULT,
                   values.data()),
          path_, operation);
  }
}

}  // namespace vt::h5
