#include "io/json.hpp"

#include <fstream>
#include <sstream>

namespace vt {

std::string to_text(const Json& json) {
  return json.dump(2, ' ', false, Json::error_handler_t::replace) + "\n";
}

Json read_json_file(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw JsonError(path + ": cannot read the file");
  std::ostringstream text;
  text << in.rdbuf();
  try {
    return Json::parse(text.str());
  } catch (const Json::parse_error& e) {
    throw JsonError(path + ": " + e.what());
  }
}

double number_at(const Json& json, std::initializer_list<std::string_view> path) {
  const Json* node = &json;
  std::string where;
  for (const std::string_view key : path) {
    if (!where.empty()) where += '.';
    where.append(key);
    if (!node->is_object() || !node->contains(key)) throw JsonError("no '" + where + "'");
    node = &(*node)[std::string(key)];
  }
  if (!node->is_number()) throw JsonError("'" + where + "' is not a number");
  return node->get<double>();
}

std::string string_or_empty(const Json& json, std::string_view key) {
  if (!json.is_object() || !json.contains(key)) return "";
  const Json& value = json[std::string(key)];
  return value.is_string() ? value.get<std::string>() : "";
}

}  // namespace vt
