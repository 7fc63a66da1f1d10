// results.h5's tables (io/series_file.hpp): written by our code and read
// back by h5py as well as by our own reader, so that a bug shared by writer
// and reader cannot hide.
#include "io/series_file.hpp"

#include <gtest/gtest.h>
#include <hdf5.h>
#include <sys/wait.h>
#include <unistd.h>

#include <bit>
#include <cmath>
#include <cstdint>
#include <filesystem>
#include <limits>
#include <stdexcept>
#include <string>
#include <vector>

#include "files.hpp"
#include "python.hpp"

namespace {

namespace fs = std::filesystem;
using vt_test::expect_runtime_error_naming;
using vt_test::python_has;
using vt_test::read_file;
using vt_test::run_python;
using vt_test::ScratchDir;

std::vector<vt::SeriesColumn> test_columns() {
  return {{"step", "1", "time step index", true},
          {"time", "s", "simulated time", false},
          {"phi", "1", "solid fraction", false},
          {"pressure", "Pa", "mean wall stress", false},
          {"phase", "1", "protocol phase", true}};
}

// Values with full 53-bit mantissas (time, pressure) catch any lossy
// conversion; phi is chosen so that its sum is exact for the h5py check.
std::vector<double> test_row(std::int64_t i) {
  const auto x = static_cast<double>(i);
  return {x, x * 1.1e-5, 0.25 * x, 4e4 * std::sin(x) + 1.0 / 3.0, static_cast<double>(i / 1000)};
}

constexpr std::int64_t kRows = 3000;  // crosses the 1024-row auto-flush twice

void write_test_series(const std::string& path, std::int64_t rows, const std::string& config) {
  vt::SeriesFile series(path, test_columns(), {{"config", config}, {"code_version", "0.1.0"}});
  for (std::int64_t i = 0; i < rows; ++i) series.append(test_row(i));
  EXPECT_EQ(series.rows_written(), rows);
}

void expect_columns_match(const std::string& path, std::int64_t rows) {
  const auto columns = test_columns();
  for (std::size_t c = 0; c < columns.size(); ++c) {
    const std::vector<double> values = vt::read_series_column(path, columns[c].name);
    ASSERT_EQ(values.size(), static_cast<std::size_t>(rows)) << columns[c].name;
    for (std::int64_t i = 0; i < rows; ++i)
      ASSERT_EQ(std::bit_cast<std::uint64_t>(values[i]), std::bit_cast<std::uint64_t>(test_row(i)[c]))
          << columns[c].name << " row " << i;
  }
}

TEST(SeriesFile, RoundTripsEveryColumnBitwiseAcrossAutoFlushes) {
  ScratchDir dir;
  const std::string path = dir.file("results.h5");
  write_test_series(path, kRows, "[run]\n");
  expect_columns_match(path, kRows);
}

TEST(SeriesFile, IntegerColumnsAreStoredAsInt64) {
  ScratchDir dir;
  const std::string path = dir.file("results.h5");
  {
    vt::SeriesFile series(path, {{"step", "1", "", true}, {"time", "s", "", false}}, {});
    // 2^60 + 1 is not a double, so 2^60 is the largest exact check we can feed
    // through the double row; it still needs more than float32 or int32.
    series.append(std::vector<double>{std::ldexp(1.0, 60), 0.5});
    series.append(std::vector<double>{-7.0, 1.5});
  }
  const hid_t file = H5Fopen(path.c_str(), H5F_ACC_RDONLY, H5P_DEFAULT);
  ASSERT_GE(file, 0);
  const hid_t step = H5Dopen2(file, "series/step", H5P_DEFAULT);
  const hid_t time = H5Dopen2(file, "series/time", H5P_DEFAULT);
  ASSERT_GE(step, 0);
  ASSERT_GE(time, 0);
  const hid_t step_type = H5Dget_type(step);
  const hid_t time_type = H5Dget_type(time);
  EXPECT_EQ(H5Tget_class(step_type), H5T_INTEGER);
  EXPECT_EQ(H5Tget_size(step_type), 8u);
  EXPECT_EQ(H5Tget_sign(step_type), H5T_SGN_2);
  EXPECT_EQ(H5Tget_class(time_type), H5T_FLOAT);
  EXPECT_EQ(H5Tget_size(time_type), 8u);

  std::int64_t steps[2] = {0, 0};
  EXPECT_GE(H5Dread(step, H5T_NATIVE_INT64, H5S_ALL, H5S_ALL, H5P_DEFAULT, steps), 0);
  EXPECT_EQ(steps[0], std::int64_t{1} << 60);
  EXPECT_EQ(steps[1], -7);

  // Extendible and chunked, so that a later flush can grow it.
  const hid_t space = H5Dget_space(step);
  hsize_t size = 0;
  hsize_t max_size = 0;
  H5Sget_simple_extent_dims(space, &size, &max_size);
  EXPECT_EQ(size, 2u);
  EXPECT_EQ(max_size, H5S_UNLIMITED);
  const hid_t properties = H5Dget_create_plist(step);
  EXPECT_EQ(H5Pget_layout(properties), H5D_CHUNKED);

  H5Pclose(properties);
  H5Sclose(space);
  H5Tclose(time_type);
  H5Tclose(step_type);
  H5Dclose(time);
  H5Dclose(step);
  H5Fclose(file);
}

TEST(SeriesFile, RootAttributesRoundTripIncludingLongConfig) {
  ScratchDir dir;
  const std::string path = dir.file("results.h5");
  // Larger than the 64 KiB an attribute may occupy in an object header.
  std::string config;
  while (config.size() < 200'000) config += "[particles]\ncount = 1200  # \"quoted\" φ\n";
  write_test_series(path, 10, config);
  EXPECT_EQ(vt::read_root_attribute(path, "config"), config);
  EXPECT_EQ(vt::read_root_attribute(path, "code_version"), "0.1.0");
}

TEST(SeriesFile, IsReadableByH5py) {
  ASSERT_TRUE(python_has("h5py, numpy")) << "no h5py for /usr/bin/python3 (scripts/install-deps.sh)";
  ScratchDir dir;
  const std::string path = dir.file("results.h5");
  write_test_series(path, kRows, "[run]\nname = \"demo\"\n");
  const std::string output = run_python(dir.path(), R"(
import h5py
f = h5py.File(')" + path + R"(', 'r')
s = f['series']
print(float(s['phi'][:].sum()), len(s['phi']), sorted(s.keys()))
print(repr(s['phi'].attrs['unit']), repr(s['pressure'].attrs['unit']), repr(s['phi'].attrs['description']))
print(repr(f.attrs['config']), repr(f.attrs['code_version']))
print(s['step'].dtype, s['time'].dtype, int(s['step'][-1]), int(s['phase'][-1]))
)");
  // sum of 0.25 i for i < 3000 = 0.25 * 3000 * 2999 / 2
  EXPECT_EQ(output,
            "1124625.0 3000 ['phase', 'phi', 'pressure', 'step', 'time']\n"
            "'1' 'Pa' 'solid fraction'\n"
            "'[run]\\nname = \"demo\"\\n' '0.1.0'\n"
            "int64 float64 2999 2\n");
}

TEST(SeriesFile, FlushedRowsAreOnDiskWhileTheWriterIsOpen) {
  ScratchDir dir;
  const std::string path = dir.file("results.h5");
  const std::string snapshot = dir.file("snapshot.h5");
  vt::SeriesFile series(path, test_columns(), {{"config", "[run]\n"}});
  // A copy of the bytes on disk is what a crash would leave behind.
  fs::copy_file(path, snapshot);
  expect_columns_match(snapshot, 0);
  EXPECT_EQ(vt::read_root_attribute(snapshot, "config"), "[run]\n");

  for (std::int64_t i = 0; i < kRows; ++i) series.append(test_row(i));
  fs::copy_file(path, snapshot, fs::copy_options::overwrite_existing);
  expect_columns_match(snapshot, 2048);  // two auto-flushes of 1024 rows

  series.flush();
  for (std::int64_t i = kRows; i < kRows + 10; ++i) series.append(test_row(i));  // not flushed
  fs::copy_file(path, snapshot, fs::copy_options::overwrite_existing);
  expect_columns_match(snapshot, kRows);
}

TEST(SeriesFile, FlushedRowsSurviveAProcessThatNeverClosesTheFile) {
  ScratchDir dir;
  const std::string path = dir.file("results.h5");
  const pid_t child = fork();
  ASSERT_GE(child, 0);
  if (child == 0) {
    // The child dies without running any destructor, like a killed run.
    try {
      auto* series = new vt::SeriesFile(path, test_columns(), {{"config", "[run]\n"}});
      for (std::int64_t i = 0; i < 1500; ++i) series->append(test_row(i));
      series->flush();
      for (std::int64_t i = 1500; i < 1510; ++i) series->append(test_row(i));
    } catch (...) {
      std::_Exit(1);
    }
    std::_Exit(0);
  }
  int status = 0;
  ASSERT_EQ(waitpid(child, &status, 0), child);
  ASSERT_TRUE(WIFEXITED(status) && WEXITSTATUS(status) == 0);
  expect_columns_match(path, 1500);
}

TEST(SeriesFile, RejectsRowsOfTheWrongLengthAndNonIntegralIntegers) {
  ScratchDir dir;
  const std::string path = dir.file("results.h5");
  vt::SeriesFile series(path, test_columns(), {});
  EXPECT_THROW(series.append(std::vector<double>{1.0, 2.0}), std::invalid_argument);
  std::vector<double> row = test_row(0);
  row.push_back(0.0);
  EXPECT_THROW(series.append(row), std::invalid_argument);
  row = test_row(0);
  row[0] = 1.5;  // step
  EXPECT_THROW(series.append(row), std::invalid_argument);
  row[0] = std::numeric_limits<double>::quiet_NaN();
  EXPECT_THROW(series.append(row), std::invalid_argument);
  row[0] = 1e19;  // beyond int64
  EXPECT_THROW(series.append(row), std::invalid_argument);
  EXPECT_EQ(series.rows_written(), 0);
  series.append(test_row(0));
  EXPECT_EQ(series.rows_written(), 1);
}


TEST(SeriesFile, ErrorsNameThePathAndWhatFailed) {
  ScratchDir dir;
  const std::string missing_dir = dir.file("no_such_dir/results.h5");
  expect_runtime_error_naming(
      [&] { vt::SeriesFile series(missing_dir, test_columns(), {}); }, {missing_dir, "create"});

  const std::string path = dir.file("results.h5");
  write_test_series(path, 3, "[run]\n");
  expect_runtime_error_naming([&] { vt::read_series_column(path, "velocity"); },
                              {path, "velocity"});
  expect_runtime_error_naming([&] { vt::read_root_attribute(path, "seed"); }, {path, "seed"});
  expect_runtime_error_naming([&] { vt::read_series_column(missing_dir, "phi"); },
                              {missing_dir, "open"});
  // Two columns of one name cannot both be datasets.
  expect_runtime_error_naming(
      [&] {
        vt::SeriesFile series(dir.file("twice.h5"), {{"phi", "1", ""}, {"phi", "1", ""}}, {});
      },
      {"twice.h5", "series/phi"});
}

}  // namespace
