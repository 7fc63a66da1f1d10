// Writing a file atomically (io/atomic_file.hpp): the old file is replaced
// whole or not at all, and no temporary is left behind.
#include "io/atomic_file.hpp"

#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <iterator>
#include <string>

#include "files.hpp"

namespace {

namespace fs = std::filesystem;
using vt_test::expect_runtime_error_naming;
using vt_test::read_file;
using vt_test::ScratchDir;

TEST(AtomicFile, ReplacesTheFileAndLeavesNoTemporary) {
  ScratchDir dir;
  const std::string path = dir.file("summary.json");
  std::ofstream(path) << "old contents, longer than the new ones";
  vt::write_file_atomically(path, "{}\n");
  EXPECT_EQ(read_file(path), "{}\n");
  EXPECT_FALSE(fs::exists(path + ".tmp"));
  EXPECT_EQ(std::distance(fs::directory_iterator(dir.path()), fs::directory_iterator()), 1);

  const std::string unwritable = dir.file("no_such_dir/summary.json");
  expect_runtime_error_naming([&] { vt::write_file_atomically(unwritable, "{}"); }, {unwritable});
  // Renaming a file over a directory fails after the temporary was written.
  fs::create_directory(dir.file("taken"));
  expect_runtime_error_naming([&] { vt::write_file_atomically(dir.file("taken"), "{}"); },
                              {dir.file("taken"), "rename"});
  EXPECT_FALSE(fs::exists(dir.file("taken.tmp")));
}

}  // namespace
