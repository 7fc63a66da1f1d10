#include "vibrotriax/json_reader.hpp"

#include <cctype>
#include <cstdlib>
#include <cstring>
#include <fstream>
#include <iterator>

#include <fmt/format.h>

namespace vt {

namespace {

class Parser {
 public:
  explicit Parser(const std::string& text) : s_(text) {}

  JsonValue document() {
    JsonValue v = value();
    skip_space();
    if (i_ != s_.size()) fail("trailing characters");
    return v;
  }

 private:
  [[noreturn]] void fail(const std::string& what) const {
    throw JsonError(fmt::format("JSON: {} at offset {}", what, i_));
  }
  void skip_space() {
    while (i_ < s_.size() && std::isspace(static_cast<unsigned char>(s_[i_]))) ++i_;
  }
  bool consume(char c) {
    skip_space();
    if (i_ < s_.size() && s_[i_] == c) {
      ++i_;
      return true;
    }
    return false;
  }
  void expect(char c) {
    if (!consume(c)) fail(fmt::format("expected '{}'", c));
  }
  bool literal(const char* word) {
    const std::size_t n = std::strlen(word);
    if (s_.compare(i_, n, word) != 0) return false;
    i_ += n;
    return true;
  }
  std::string string() {
    expect('"');
    std::string out;
    while (true) {
      if (i_ >= s_.size()) fail("unterminated string");
      const char c = s_[i_++];
      if (c == '"') return out;
      if (c != '\\') {
        out += c;
        continue;
      }
      if (i_ >= s_.size()) fail("bad escape");
      switch (const char e = s_[i_++]) {
        case 'b': out += '\b'; break;
        case 'f': out += '\f'; break;
        case 'n': out += '\n'; break;
        case 'r': out += '\r'; break;
        case 't': out += '\t'; break;
        case 'u': {
          if (i_ + 4 > s_.size()) fail("bad \\u escape");
          const unsigned long code = std::strtoul(s_.substr(i_, 4).c_str(), nullptr, 16);
          i_ += 4;
          out += code < 0x80 ? static_cast<char>(code) : '?';  // our files are ASCII
          break;
        }
        default: out += e;  // \" \\ \/
      }
    }
  }
  JsonValue value() {
    skip_space();
    if (i_ >= s_.size()) fail("unexpected end");
    JsonValue v;
    const char c = s_[i_];
    if (c == '{') {
      v.kind = JsonValue::Kind::Object;
      ++i_;
      if (consume('}')) return v;
      do {
        skip_space();
        v.keys.push_back(string());
        expect(':');
        v.values.push_back(value());
      } while (consume(','));
      expect('}');
    } else if (c == '[') {
      v.kind = JsonValue::Kind::Array;
      ++i_;
      if (consume(']')) return v;
      do v.values.push_back(value());
      while (consume(','));
      expect(']');
    } else if (c == '"') {
      v.kind = JsonValue::Kind::String;
      v.text = string();
    } else if (literal("true")) {
      v.kind = JsonValue::Kind::Boolean;
      v.boolean = true;
    } else if (literal("false")) {
      v.kind = JsonValue::Kind::Boolean;
    } else if (literal("null")) {
      v.kind = JsonValue::Kind::Null;
    } else {
      const char* begin = s_.c_str() + i_;
      char* end = nullptr;
      v.number = std::strtod(begin, &end);
      if (end == begin) fail("unexpected character");
      v.kind = JsonValue::Kind::Number;
      i_ += static_cast<std::size_t>(end - begin);
    }
    return v;
  }

  const std::string& s_;
  std::size_t i_ = 0;
};

}  // namespace

const JsonValue* JsonValue::find(const std::string& key) const {
  for (std::size_t k = 0; k < keys.size(); ++k)
    if (keys[k] == key) return &values[k];
  return nullptr;
}

double JsonValue::number_at(const std::vector<std::string>& path) const {
  const JsonValue* v = this;
  std::string where;
  for (const std::string& key : path) {
    where += where.empty() ? key : "." + key;
    v = v->find(key);
    if (v == nullptr) throw JsonError("JSON: no key '" + where + "'");
  }
  if (v->kind != Kind::Number) throw JsonError("JSON: '" + where + "' is not a number");
  return v->number;
}

std::string JsonValue::string_or_empty(const std::string& key) const {
  const JsonValue* v = find(key);
  return v != nullptr && v->kind == Kind::String ? v->text : "";
}

JsonValue parse_json(const std::string& text) { return Parser(text).document(); }

JsonValue read_json_file(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw JsonError("cannot read " + path);
  const std::string text{std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>()};
  try {
    return parse_json(text);
  } catch (const JsonError& e) {
    throw JsonError(path + ": " + e.what());
  }
}

}  // namespace vt
