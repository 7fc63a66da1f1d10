// summary.json's writer and reader (io/json.hpp, nlohmann-json as configured
// there): doubles read back bitwise by Python's json as well as by our own
// reader, text that is not UTF-8 still written, errors that name the file.
#include "io/json.hpp"

#include <gtest/gtest.h>

#include <bit>
#include <cstdint>
#include <filesystem>
#include <fstream>
#include <limits>
#include <string>
#include <vector>

#include "files.hpp"
#include "io/atomic_file.hpp"
#include "python.hpp"

namespace {

namespace fs = std::filesystem;
using vt_test::expect_runtime_error_naming;
using vt_test::python_has;
using vt_test::run_python;
using vt_test::ScratchDir;

TEST(Json, DoublesReadBackBitwiseInPython) {
  ASSERT_TRUE(python_has("json")) << "no /usr/bin/python3";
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
  const std::string output = run_python(dir.path(), R"(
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
  ASSERT_TRUE(python_has("json")) << "no /usr/bin/python3";
  ScratchDir dir;
  const std::string path = dir.file("summary.json");
  vt::write_file_atomically(path, text);
  const std::string output = run_python(dir.path(), R"(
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

}  // namespace
