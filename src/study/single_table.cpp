#include "study/single_table.hpp"

#include <filesystem>
#include <system_error>

#include <fmt/format.h>

#include "config/config.hpp"

namespace vt {

const toml::table& read_single_table(const std::string& path, const std::string& name,
                                     toml::table& root) {
  std::error_code error;
  if (!std::filesystem::is_regular_file(path, error))
    throw ConfigError(fmt::format("cannot read {} file '{}'", name, path));
  try {
    root = toml::parse_file(path);
  } catch (const toml::parse_error& e) {
    const std::string what = e.description().empty() ? "cannot read" : std::string(e.description());
    throw ConfigError(fmt::format("{}:{}: {}", path, e.source().begin.line, what));
  }
  for (auto&& [key, node] : root)
    if (key.str() != name)
      throw ConfigError(fmt::format("{}:{}: unknown table '{}': a {} file has only [{}]", path,
                                    key.source().begin.line, key.str(), name, name));
  const toml::table* table = root[name].as_table();
  if (table == nullptr) throw ConfigError(fmt::format("{}: the table [{}] is missing", path, name));
  return *table;
}

}  // namespace vt
