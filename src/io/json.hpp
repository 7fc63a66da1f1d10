// JSON (summary.json, bench results) through nlohmann-json, with keys kept in
// the order written. Doubles are written in the shortest form that reads
// back to the same bits, NaN and infinity as null.
#pragma once

#include <initializer_list>
#include <stdexcept>
#include <string>
#include <string_view>

#include <nlohmann/json.hpp>

namespace vt {

using Json = nlohmann::ordered_json;

struct JsonError : std::runtime_error {
  using std::runtime_error::runtime_error;
};

// Pretty-printed with two spaces per level and a final newline; text that
// is not UTF-8 (a path in an error message, say) is replaced, not refused.
std::string to_text(const Json& json);

// Reads a JSON file; throws JsonError naming the file.
Json read_json_file(const std::string& path);

// The number at a path of object keys; throws JsonError naming the path.
double number_at(const Json& json, std::initializer_list<std::string_view> path);

// The string member `key`, or "" when absent or not a string.
std::string string_or_empty(const Json& json, std::string_view key);

}  // namespace vt
