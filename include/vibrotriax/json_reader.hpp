// Reads back the JSON files we write (summary.json): objects, arrays,
// strings, numbers, booleans and null. Numbers are parsed with strtod, so a
// double written in shortest round-trip form reads back to the same bits.
#pragma once

#include <stdexcept>
#include <string>
#include <vector>

namespace vt {

struct JsonError : std::runtime_error {
  using std::runtime_error::runtime_error;
};

struct JsonValue {
  enum class Kind { Null, Boolean, Number, String, Array, Object } kind = Kind::Null;
  bool boolean = false;
  double number = 0.0;
  std::string text;               // a string's value
  std::vector<std::string> keys;  // an object's keys, in order
  std::vector<JsonValue> values;  // an object's values, or an array's items

  // The member `key` of an object, or nullptr.
  const JsonValue* find(const std::string& key) const;
  // The number at a path of object keys; throws JsonError naming the path.
  double number_at(const std::vector<std::string>& path) const;
  // The string member `key`, or "" when absent or not a string.
  std::string string_or_empty(const std::string& key) const;
};

// Throws JsonError with the offset of the first problem.
JsonValue parse_json(const std::string& text);
// Throws JsonError naming the file.
JsonValue read_json_file(const std::string& path);

}  // namespace vt
