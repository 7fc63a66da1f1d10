// The mutations of real configs that the robustness test feeds to the
// config reader (test_robustness.cpp): values replaced by wrong types, huge
// or non-finite numbers, keys misspelt or made up, lines dropped, doubled or
// cut, overrides of any of these; reproducible from Rng's seed.
#pragma once

#include <cstddef>
#include <cstdint>
#include <string>
#include <vector>

#include "checkpoint_forgery.hpp"
#include "config/config.hpp"

namespace vt_forgery {

inline std::vector<std::string> split_lines(const std::string& text) {
  std::vector<std::string> lines;
  std::size_t start = 0;
  while (start <= text.size()) {
    const std::size_t end = text.find('\n', start);
    if (end == std::string::npos) {
      if (start < text.size()) lines.push_back(text.substr(start));
      break;
    }
    lines.push_back(text.substr(start, end - start));
    start = end + 1;
  }
  return lines;
}

inline std::string join_lines(const std::vector<std::string>& lines) {
  std::string text;
  for (const std::string& line : lines) text += line + "\n";
  return text;
}


struct ConfigCase {
  std::string kind;
  std::string text;
  std::vector<std::string> overrides;
};

// Lines of the form `key = value` (not sections, comments, blank lines).
inline std::vector<std::size_t> assignment_lines(const std::vector<std::string>& lines) {
  std::vector<std::size_t> found;
  for (std::size_t i = 0; i < lines.size(); ++i) {
    const auto eq = lines[i].find('=');
    const auto first = lines[i].find_first_not_of(" \t");
    if (eq != std::string::npos && first != std::string::npos && lines[i][first] != '#' &&
        lines[i][first] != '[')
      found.push_back(i);
  }
  return found;
}

// Replaces the value of one random `key = value` line (keeping its comment off).
inline std::string replace_a_value(Rng& rng, const std::string& text, const std::string& value) {
  std::vector<std::string> lines = split_lines(text);
  const auto candidates = assignment_lines(lines);
  if (candidates.empty()) return text + "\n[particles]\nradius = " + value + "\n";
  std::string& line = lines[rng.pick(candidates)];
  line = line.substr(0, line.find('=') + 1) + " " + value;
  return join_lines(lines);
}

inline const std::vector<std::string> kWrongTypes = {
    "\"text\"", "'literal'", "true", "false", "[1, 2, 3]", "[]", "{ a = 1 }", "{}",
    "1979-05-27", "07:32:00", "1979-05-27T07:32:00Z", "\"\"", "\"\"\"multi\nline\"\"\"",
    "1.5", "2", "-7", "0x1F", "0o17", "0b101", "1_000", "[[1], [2.0]]", "\"0.01\"",
    "yes", "on", "null", "None", "", "=", "1 2", "1.0.0", ".5", "5.", "1e", "--1"};

inline const std::vector<std::string> kHugeNumbers = {
    "1e308", "-1e308", "1.7976931348623157e308", "1e309", "-1e309", "4.9e-324", "1e-320",
    "2.2250738585072014e-308", "9223372036854775807", "-9223372036854775808",
    "9223372036854775808", "99999999999999999999999", "-99999999999999999999", "0", "-0",
    "0.0", "-0.0", "1e100", "1e-100", "123456789012345678901234567890.0", "+1e30", "1e+300",
    "0.000000000000000000000000000000000000001"};

inline const std::vector<std::string> kNonFinite = {"nan", "+nan", "-nan", "inf",      "+inf", "-inf",
                                                    "NaN", "Inf",  "infinity", "nan.0", "1e999"};

inline const std::vector<std::string> kKeyNames = [] {
  std::vector<std::string> names;
  for (const auto& [key, value] : vt::key_values(vt::Config{})) names.push_back(key);
  return names;
}();

inline std::string random_identifier(Rng& rng) {
  static const std::string letters = "abcdefghijklmnopqrstuvwxyz_";
  std::string id;
  const std::size_t length = 1 + rng.below(14);
  for (std::size_t i = 0; i < length; ++i) id += letters[rng.below(letters.size())];
  return id;
}

// A key that exists, one off by a typo, or a made-up one.
inline std::string random_key(Rng& rng) {
  std::string key = rng.pick(kKeyNames);
  switch (rng.below(4)) {
    case 0: return key;
    case 1: key[rng.below(key.size())] = static_cast<char>('a' + rng.below(26)); return key;
    case 2: return key.substr(0, key.find('.') + 1) + random_identifier(rng);
    default: return random_identifier(rng) + "." + random_identifier(rng);
  }
}

inline std::string random_value(Rng& rng) {
  switch (rng.below(5)) {
    case 0: return rng.pick(kWrongTypes);
    case 1: return rng.pick(kHugeNumbers);
    case 2: return rng.pick(kNonFinite);
    case 3: return std::to_string(static_cast<std::int64_t>(rng.next() % 4000) - 1000);
    default: {
      char text[64];
      const double mantissa = static_cast<double>(rng.next() % 100000) / 1000.0;
      std::snprintf(text, sizeof text, "%.17ge%d", mantissa,
                    static_cast<int>(rng.below(40)) - 20);
      return text;
    }
  }
}

inline ConfigCase mutate_config(Rng& rng, const std::vector<std::string>& seeds, int kind) {
  const std::string& seed = rng.pick(seeds);
  ConfigCase c;
  switch (kind) {
    case 0:
      c.kind = "truncated";
      c.text = seed.substr(0, rng.below(seed.size() + 1));
      break;
    case 1:
      c.kind = "bit flips";
      c.text = seed;
      flip_bits(rng, c.text, 0, c.text.size(), 1 + static_cast<int>(rng.below(8)));
      break;
    case 2:
      c.kind = "wrong type";
      c.text = replace_a_value(rng, seed, rng.pick(kWrongTypes));
      break;
    case 3:
      c.kind = "huge or tiny number";
      c.text = replace_a_value(rng, seed, rng.pick(kHugeNumbers));
      break;
    case 4:
      c.kind = "NaN or infinity";
      c.text = replace_a_value(rng, seed, rng.pick(kNonFinite));
      break;
    case 5: {
      c.kind = "empty or blank";
      const std::vector<std::string> blanks = {"", " ", "\n", "\n\n\n", "\t", "#", "# only a comment\n",
                                               "\r\n", "\xEF\xBB\xBF", "[particles]\n", "[cell]",
                                               "[particles]\n[cell]\n[random]\n"};
      c.text = rng.pick(blanks) + std::string(rng.below(3), ' ');
      break;
    }
    case 6:
      c.kind = "binary junk";
      c.text = random_bytes(rng, rng.below(2048));
      if (rng.chance(30)) c.text = seed.substr(0, rng.below(seed.size())) + c.text;
      break;
    case 7: {
      c.kind = "deleted lines";
      std::vector<std::string> lines = split_lines(seed);
      for (std::size_t k = 1 + rng.below(5); k > 0 && !lines.empty(); --k)
        lines.erase(lines.begin() + static_cast<std::ptrdiff_t>(rng.below(lines.size())));
      c.text = join_lines(lines);
      break;
    }
    case 8: {
      c.kind = "duplicated lines";
      std::vector<std::string> lines = split_lines(seed);
      for (std::size_t k = 1 + rng.below(3); k > 0 && !lines.empty(); --k) {
        const std::string line = lines[rng.below(lines.size())];
        lines.insert(lines.begin() + static_cast<std::ptrdiff_t>(rng.below(lines.size() + 1)), line);
      }
      c.text = join_lines(lines);
      break;
    }
    case 9: {
      c.kind = "random keys";
      std::vector<std::string> lines = split_lines(seed);
      const std::string key = random_key(rng);
      std::string line;
      switch (rng.below(4)) {
        case 0: line = key.substr(key.find('.') + 1) + " = " + random_value(rng); break;
        case 1: line = "[" + random_identifier(rng) + "]"; break;
        case 2: line = key + " = " + random_value(rng); break;  // a dotted key
        default: line = "[" + key.substr(0, key.find('.')) + "]\n" +
                        key.substr(key.find('.') + 1) + " = " + random_value(rng);
      }
      lines.insert(lines.begin() + static_cast<std::ptrdiff_t>(rng.below(lines.size() + 1)), line);
      c.text = join_lines(lines);
      break;
    }
    case 10: {
      c.kind = "shuffled lines";
      std::vector<std::string> lines = split_lines(seed);
      for (std::size_t i = lines.size(); i > 1; --i) std::swap(lines[i - 1], lines[rng.below(i)]);
      c.text = join_lines(lines);
      break;
    }
    case 11: {
      c.kind = "overrides";
      c.text = seed;
      const std::vector<std::string> shapes = {"{k}={v}", "{k} = {v}", "{k}=", "={v}", "{k}",
                                               "", "=", "{k}=={v}", " {k} ={v} "};
      for (std::size_t k = 1 + rng.below(3); k > 0; --k) {
        std::string shape = rng.pick(shapes);
        const std::string key = random_key(rng), value = random_value(rng);
        if (const auto at = shape.find("{k}"); at != std::string::npos) shape.replace(at, 3, key);
        if (const auto at = shape.find("{v}"); at != std::string::npos) shape.replace(at, 3, value);
        c.overrides.push_back(shape);
      }
      break;
    }
    case 12: {
      c.kind = "structure";
      const std::size_t depth = 1 + rng.below(3000);
      switch (rng.below(8)) {
        case 0: c.text = "[particles]\ncount = " + std::string(depth, '[') + std::string(depth, ']'); break;
        case 1: c.text = "[particles]\ncount = " + std::string(depth, '['); break;
        case 2: c.text = "x = " + std::string(depth, '{'); break;
        case 3: c.text = "[[particles]]\ncount = 10\n[[particles]]\ncount = 20\n"; break;
        case 4: c.text = "[particles]\ninitial_file = \"" + std::string(depth * 50, 'a') + "\"\n"; break;
        case 5: c.text = std::string(depth, '[') + "particles" + std::string(depth, ']'); break;
        case 6: c.text = "particles = { count = 10, radius = 0.01 }\n" + seed; break;
        default: c.text = seed + "\n[particles.sub]\nx = 1\n"; break;
      }
      break;
    }
    default: {
      c.kind = "in-type values";
      // Plausible numbers of the right type over many magnitudes: most
      // parse, and exercise the range and cross-field checks.
      std::vector<std::string> lines = split_lines(seed);
      const auto candidates = assignment_lines(lines);
      for (std::size_t k = 1 + rng.below(3); k > 0 && !candidates.empty(); --k) {
        std::string& line = lines[rng.pick(candidates)];
        const std::string value = line.substr(line.find('=') + 1);
        const bool is_float = value.find_first_of(".e") != std::string::npos;
        std::string replacement;
        if (is_float) {
          char text[64];
          std::snprintf(text, sizeof text, "%s%.6ge%d", rng.chance(15) ? "-" : "",
                        1.0 + static_cast<double>(rng.below(9000)) / 1000.0,
                        static_cast<int>(rng.below(24)) - 12);
          replacement = text;
        } else if (value.find_first_of("0123456789") != std::string::npos) {
          replacement = std::to_string(static_cast<std::int64_t>(rng.below(5000)) - 50);
        } else {
          replacement = rng.chance(50) ? "true" : "false";
        }
        line = line.substr(0, line.find('=') + 1) + " " + replacement;
      }
      c.text = join_lines(lines);
    }
  }
  return c;
}

}  // namespace vt_forgery
