// Everything in an HDF5 file, read with the HDF5 C library (not the
// project's readers), for comparing two files dataset by dataset
// (test_checkpoint_cli.cpp, test_checkpoint_sandbox.cpp).
#pragma once

#include <hdf5.h>

#include <algorithm>
#include <map>
#include <stdexcept>
#include <string>
#include <vector>

#include "cli_test_support.hpp"

namespace vt_cli_test {

// Everything in an HDF5 file: each dataset's raw bytes in its stored type
// (with a description of type and shape), and the root's string attributes.
struct H5Contents {
  std::map<std::string, std::string> shapes;
  std::map<std::string, std::vector<unsigned char>> bytes;
  std::map<std::string, std::string> root_attributes;
};

inline void collect_datasets(hid_t group, const std::string& prefix, H5Contents& contents) {
  H5G_info_t info;
  if (H5Gget_info(group, &info) < 0) throw std::runtime_error("cannot list " + prefix);
  for (hsize_t i = 0; i < info.nlinks; ++i) {
    char name[512] = {};
    H5Lget_name_by_idx(group, ".", H5_INDEX_NAME, H5_ITER_INC, i, name, sizeof name, H5P_DEFAULT);
    const std::string path = prefix + name;
    const hid_t object = H5Oopen(group, name, H5P_DEFAULT);
    if (object < 0) throw std::runtime_error("cannot open " + path);
    if (H5Iget_type(object) == H5I_GROUP) {
      collect_datasets(object, path + "/", contents);
    } else if (H5Iget_type(object) == H5I_DATASET) {
      const hid_t type = H5Dget_type(object);
      const hid_t space = H5Dget_space(object);
      const hssize_t n = H5Sget_simple_extent_npoints(space);
      const std::size_t size = H5Tget_size(type);
      contents.shapes[path] = "class " + std::to_string(H5Tget_class(type)) + ", " +
                              std::to_string(size) + " bytes x " + std::to_string(n) +
                              ", rank " + std::to_string(H5Sget_simple_extent_ndims(space));
      std::vector<unsigned char> data(static_cast<std::size_t>(std::max<hssize_t>(n, 0)) * size);
      if (!data.empty() && H5Dread(object, type, H5S_ALL, H5S_ALL, H5P_DEFAULT, data.data()) < 0)
        throw std::runtime_error("cannot read " + path);
      contents.bytes[path] = std::move(data);
      H5Sclose(space);
      H5Tclose(type);
    }
    H5Oclose(object);
  }
}

inline herr_t collect_attribute(hid_t location, const char* name, const H5A_info_t*, void* data) {
  auto& attributes = *static_cast<std::map<std::string, std::string>*>(data);
  attributes[name] = read_string_attribute(location, name).value_or("<not a string>");
  return 0;
}

inline H5Contents read_h5_contents(const std::string& path) {
  H5Eset_auto2(H5E_DEFAULT, nullptr, nullptr);
  const hid_t file = H5Fopen(path.c_str(), H5F_ACC_RDONLY, H5P_DEFAULT);
  if (file < 0) throw std::runtime_error("cannot open " + path + " with HDF5");
  H5Contents contents;
  try {
    collect_datasets(file, "", contents);
    hsize_t index = 0;
    H5Aiterate2(file, H5_INDEX_NAME, H5_ITER_INC, &index, collect_attribute,
                &contents.root_attributes);
  } catch (...) {
    H5Fclose(file);
    throw;
  }
  H5Fclose(file);
  return contents;
}

}  // namespace vt_cli_test
