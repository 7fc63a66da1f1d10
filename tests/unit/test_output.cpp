// Output files: the HDF5 time series and the JSON summary. Both are read back
// by independent readers (h5py, Python's json) as well as by our own code,
// so that a bug shared by writer and reader cannot hide.
#include "io/atomic_file.hpp"
#include "io/json.hpp"
#include "io/series_file.hpp"

#include <gtest/gtest.h>
#include <hdf5.h>
#include <sys/wait.h>
#include <unistd.h>

#include <bit>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <limits>
#include <sstream>
#include <stdexcept>
#include <string>
#include <vector>

namespace {

namespace fs = std::filesystem;

// A fresh directory per test, removed afterwards.
class ScratchDir {
 public:
  ScratchDir() {
    const auto* test = ::testing::UnitTest::GetInstance()->current_test_info();
    path_ = fs::path(::testing::TempDir()) /
            ("vt_output_" + std::string(test->name()) + "_" + std::to_string(getpid()));
    fs::remove_all(path_);
    fs::create_directories(path_);
  }
  ~ScratchDir() {
    std::error_code ignored;
    fs::remove_all(path_, ignored);
  }
  ScratchDir(const ScratchDir&) = delete;
  ScratchDir& operator=(const ScratchDir&) = delete;
  std::string file(const std::string& name) const { return (path_ / name).string(); }
  const fs::path& path() const { return path_; }

 private:
  fs::path path_;
};

std::string read_text(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  return {std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>()};
}

bool python_has(const std::string& module) {
  const std::string command = "/usr/bin/python3 -c 'import " + module + "' >/dev/null 2>&1";
  return std::system(command.c_str()) == 0;
}

// Runs a Python script (written to a file, which avoids shell quoting) and
// returns what it printed; stderr is included so that a traceback shows up
// in the failed comparison.
std::string run_python(const ScratchDir& dir, const std::string& script) {
  const std::string script_path = dir.file("check.py");
  std::ofstream(script_path) << script;
  const std::string command = "/usr/bin/python3 " + script_path + " 2>&1";
  std::FILE* pipe = popen(command.c_str(), "r");
  if (pipe == nullptr) return "popen failed";
  std::string output;
  char buffer[4096];
  for (std::size_t n; (n = std::fread(buffer, 1, sizeof buffer, pipe)) > 0;) output.append(buffer, n);
  const int status = pclose(pipe);
  if (status != 0) output += "[exit status " + std::to_string(status) + "]";
  return output;
}

// ---------------------------------------------------------------------------
// SeriesFile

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
  if (!python_has("h5py")) GTEST_SKIP() << "/usr/bin/python3 has no h5py";
  ScratchDir dir;
  const std::string path = dir.file("results.h5");
  write_test_series(path, kRows, "[run]\nname = \"demo\"\n");
  const std::string output = run_python(dir, R"(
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

// Checks that `call` throws std::runtime_error mentioning every one of `parts`.
template <typename Call>
void expect_runtime_error_naming(Call call, const std::vector<std::string>& parts) {
  try {
    call();
    ADD_FAILURE() << "no exception";
  } catch (const std::runtime_error& error) {
    for (const std::string& part : parts)
      EXPECT_NE(std::string(error.what()).find(part), std::string::npos)
          << "'" << error.what() << "' does not mention '" << part << "'";
  }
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

// ---------------------------------------------------------------------------
// JSON (nlohmann-json, as configured in io/json.hpp)

TEST(Json, DoublesReadBackBitwiseInPython) {
  if (!python_has("json")) GTEST_SKIP() << "no /usr/bin/python3";
  const std::vector<double> values = {0.1,
                                      1e-300,
                                      12345.678901234567,
                                      -0.0,
                                      1.0,
                                      1.0 / 3.0,
                                      5e-324,  // smallest subnormal
                                      std::numeric_limits<double>::max(),
                                      -2.5e22};
  vt::Json numbers = vt::Json::object();
  for (std::size_t i = 0; i < values.size(); ++i) numbers["v" + std::to_string(i)] = values[i];
  vt::Json summary;
  summary["numbers"] = numbers;
  summary["nan"] = std::numeric_limits<double>::quiet_NaN();
  summary["inf"] = -std::numeric_limits<double>::infinity();

  ScratchDir dir;
  const std::string path = dir.file("summary.json");
  vt::write_file_atomically(path, vt::to_text(summary));
  const std::string output = run_python(dir, R"(
import json, struct
d = json.load(open(')" + path + R"('))
for key, x in d['numbers'].items():
    print(key, type(x).__name__, struct.unpack('<q', struct.pack('<d', x))[0])
print(d['nan'], d['inf'])
)");
  std::string expected;
  for (std::size_t i = 0; i < values.size(); ++i)
    expected += "v" + std::to_string(i) + " float " +
                std::to_string(std::bit_cast<std::int64_t>(values[i])) + "\n";
  expected += "None None\n";
  EXPECT_EQ(output, expected);
  // And in our own reader, in the order written.
  const vt::Json back = vt::read_json_file(path);
  std::size_t i = 0;
  for (const auto& [key, x] : back["numbers"].items()) {
    EXPECT_EQ(key, "v" + std::to_string(i));
    EXPECT_EQ(std::bit_cast<std::int64_t>(x.get<double>()), std::bit_cast<std::int64_t>(values[i]));
    ++i;
  }
  EXPECT_EQ(i, values.size());
}

TEST(Json, TextThatIsNotUtf8IsStillWrittenAndReadsInPython) {
  // An error message naming a file whose name is not UTF-8: summary.json of
  // the failed run must still be written (the bytes replaced), not throw.
  vt::Json summary;
  summary["status"] = "failed";
  summary["error"] = std::string("/data/run\xff\xfe/results.h5: cannot create file");
  summary["quote"] = "say \"hi\" C:\\dir\nline\ttab\x01 φ";
  std::string text;
  ASSERT_NO_THROW(text = vt::to_text(summary));
  EXPECT_EQ(text.back(), '\n');
  if (!python_has("json")) GTEST_SKIP() << "no /usr/bin/python3";
  ScratchDir dir;
  const std::string path = dir.file("summary.json");
  vt::write_file_atomically(path, text);
  const std::string output = run_python(dir, R"(
import json
d = json.load(open(')" + path + R"(', encoding='utf-8'))
print(d['status'], d['error'].startswith('/data/run'), d['error'].endswith('cannot create file'))
print(d['quote'] == 'say "hi" C:\\dir\nline\ttab\x01 \u03c6')
)");
  EXPECT_EQ(output, "failed True True\nTrue\n");
}

TEST(Json, ReadErrorsNameTheFileAndThePath) {
  ScratchDir dir;
  const std::string path = dir.file("summary.json");
  std::ofstream(path) << "{\"stages\": {\"vibration\": {\"steps\": 3}}, \"status\": 7}";
  const vt::Json summary = vt::read_json_file(path);
  EXPECT_EQ(vt::number_at(summary, {"stages", "vibration", "steps"}), 3.0);
  EXPECT_EQ(vt::string_or_empty(summary, "status"), "");  // not a string
  try {
    vt::number_at(summary, {"stages", "vibration", "wall_seconds"});
    ADD_FAILURE() << "a missing path must throw";
  } catch (const vt::JsonError& e) {
    EXPECT_NE(std::string(e.what()).find("stages.vibration.wall_seconds"), std::string::npos);
  }
  std::ofstream(path) << "{\"truncated\": ";
  expect_runtime_error_naming([&] { vt::read_json_file(path); }, {path});
  expect_runtime_error_naming([&] { vt::read_json_file(dir.file("missing.json")); },
                              {dir.file("missing.json")});
}

TEST(AtomicFile, ReplacesTheFileAndLeavesNoTemporary) {
  ScratchDir dir;
  const std::string path = dir.file("summary.json");
  std::ofstream(path) << "old contents, longer than the new ones";
  vt::write_file_atomically(path, "{}\n");
  EXPECT_EQ(read_text(path), "{}\n");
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
