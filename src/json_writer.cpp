#include "vibrotriax/json_writer.hpp"

#include <fmt/format.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <stdexcept>
#include <utility>

namespace vt {

namespace {

// JSON (RFC 8259) requires escaping quote, backslash and the control
// characters below 0x20; everything else, including UTF-8, passes through.
std::string quoted(const std::string& text) {
  std::string out = "\"";
  for (const char c : text) {
    switch (c) {
      case '"': out += "\\\""; break;
      case '\\': out += "\\\\"; break;
      case '\n': out += "\\n"; break;
      case '\r': out += "\\r"; break;
      case '\t': out += "\\t"; break;
      case '\b': out += "\\b"; break;
      case '\f': out += "\\f"; break;
      default:
        if (static_cast<unsigned char>(c) < 0x20)
          out += fmt::format("\\u{:04x}", static_cast<unsigned>(c));
        else
          out += c;
    }
  }
  return out + "\"";
}

std::string number(double value) {
  // JSON has no NaN or infinity; null is what Python's json and most readers
  // accept, and it is visibly "no value" in the summary.
  if (!std::isfinite(value)) return "null";
  // fmt's "{}" is the shortest text that parses back to the same double.
  std::string text = fmt::format("{}", value);
  // Keep integral doubles floats for the reader ("1" would load as an int).
  if (text.find_first_of(".e") == std::string::npos) text += ".0";
  return text;
}

// errno after a failed call; EIO in case the call did not set it, so that a
// failure can never read as success.
int last_error() { return errno != 0 ? errno : EIO; }

[[noreturn]] void fail(const std::string& path, const std::string& operation, int error) {
  throw std::runtime_error(path + ": " + operation + " (" + std::strerror(error) + ")");
}

}  // namespace

JsonObject& JsonObject::add_member(const std::string& key, std::string scalar) {
  Member member{quoted(key), std::move(scalar), 0};
  const bool duplicate = std::any_of(members_.begin(), members_.end(),
                                     [&](const Member& m) { return m.key == member.key; });
  if (duplicate) throw std::invalid_argument("JSON object already has the key " + member.key);
  members_.push_back(std::move(member));
  return *this;
}

JsonObject& JsonObject::add(const std::string& key, double value) {
  return add_member(key, number(value));
}

JsonObject& JsonObject::add(const std::string& key, std::int64_t value) {
  return add_member(key, fmt::format("{}", value));
}

JsonObject& JsonObject::add(const std::string& key, bool value) {
  return add_member(key, value ? "true" : "false");
}

JsonObject& JsonObject::add(const std::string& key, const std::string& value) {
  return add_member(key, quoted(value));
}

JsonObject& JsonObject::add(const std::string& key, const JsonObject& value) {
  add_member(key, "");
  members_.back().child = children_.size();
  children_.push_back(value);
  return *this;
}

std::string JsonObject::dump(int indent) const { return dump_at(std::max(indent, 0), 0); }

std::string JsonObject::dump_at(int indent, int depth) const {
  if (members_.empty()) return "{}";
  const std::string member_indent(static_cast<std::size_t>(indent * (depth + 1)), ' ');
  std::string out = "{\n";
  for (std::size_t i = 0; i < members_.size(); ++i) {
    const Member& member = members_[i];
    out += member_indent + member.key + ": ";
    out += member.scalar.empty() ? children_[member.child].dump_at(indent, depth + 1)
                                 : member.scalar;
    out += i + 1 < members_.size() ? ",\n" : "\n";
  }
  return out + std::string(static_cast<std::size_t>(indent * depth), ' ') + "}";
}

void write_file_atomically(const std::string& path, const std::string& content) {
  const std::string temporary = path + ".tmp";
  std::FILE* file = std::fopen(temporary.c_str(), "wb");
  if (file == nullptr) fail(temporary, "cannot create file", last_error());
  // fsync before rename: otherwise a crash can leave the new name pointing
  // at a file whose data never reached the disk.
  int error = 0;
  if (std::fwrite(content.data(), 1, content.size(), file) != content.size() ||
      std::fflush(file) != 0 || fsync(fileno(file)) != 0)
    error = last_error();
  if (std::fclose(file) != 0 && error == 0) error = last_error();
  if (error != 0) {
    std::remove(temporary.c_str());
    fail(temporary, "cannot write file", error);
  }
  if (std::rename(temporary.c_str(), path.c_str()) != 0) {
    error = last_error();
    std::remove(temporary.c_str());
    fail(path, "cannot rename " + temporary + " over it", error);
  }
}

}  // namespace vt
