// A small ordered JSON object writer for summary.json (no dependency needed).
#pragma once

#include <cstddef>
#include <cstdint>
#include <string>
#include <vector>

namespace vt {

// Keys are written in the order they were added; adding a key twice throws
// std::invalid_argument (a reader would silently keep only one of them).
class JsonObject {
 public:
  JsonObject& add(const std::string& key, double value);        // NaN/inf -> null
  JsonObject& add(const std::string& key, std::int64_t value);
  JsonObject& add(const std::string& key, int value) { return add(key, std::int64_t{value}); }
  JsonObject& add(const std::string& key, bool value);
  JsonObject& add(const std::string& key, const std::string& value);
  JsonObject& add(const std::string& key, const char* value) { return add(key, std::string(value)); }
  JsonObject& add(const std::string& key, const JsonObject& value);
  // Doubles are written in the shortest form that reads back exactly (as a
  // float: 1.0 is "1.0", not "1"). Pretty-printed with `indent` spaces per
  // level; no trailing newline.
  std::string dump(int indent = 2) const;

 private:
  struct Member {
    std::string key;       // already quoted and escaped
    std::string scalar;    // serialised value; empty for a nested object
    std::size_t child = 0; // index into children_ when `scalar` is empty
  };
  // Nested objects are kept whole and serialised in dump(), because their
  // indentation depends on how deep they end up.
  std::vector<Member> members_;
  std::vector<JsonObject> children_;
  JsonObject& add_member(const std::string& key, std::string scalar);
  std::string dump_at(int indent, int depth) const;
};

// Writes to `path.tmp`, flushes and fsyncs it, renames it over `path`: a
// reader sees the old file or the new one, never a torn one. Throws
// std::runtime_error naming the path on failure.
void write_file_atomically(const std::string& path, const std::string& content);

}  // namespace vt
