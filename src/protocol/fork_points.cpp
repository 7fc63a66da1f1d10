#include "protocol/fork_points.hpp"

#include <algorithm>

#include <fmt/format.h>

namespace vt {

namespace {

struct KeyRule {
  std::string_view key;   // a whole key, or a section ending in '.'
  ProtocolPoint from;
};

// Every key not named here matters from the start (the specimen, the material,
// the integrator, the confining pressure).
constexpr KeyRule kKeyRules[] = {
    // Read at every step of the compaction, to decide when it ends: a state
    // saved before its end can still take them.
    {"compaction.stress_tolerance", ProtocolPoint::DuringCompaction},
    {"compaction.unbalanced_tolerance", ProtocolPoint::DuringCompaction},
    {"compaction.max_time", ProtocolPoint::DuringCompaction},
    {"shear.", ProtocolPoint::EndOfCompaction},
    {"particles.friction", ProtocolPoint::EndOfCompaction},
    {"vibration.", ProtocolPoint::PointA},
    {"output.", ProtocolPoint::Never},
};

bool rule_matches(const KeyRule& rule, std::string_view key) {
  return rule.key.ends_with('.') ? key.starts_with(rule.key) : key == rule.key;
}

// "shear.* and particles.friction" for the rules a state at `point` allows.
std::string allowed_keys(ProtocolPoint point) {
  std::string text;
  for (const KeyRule& rule : kKeyRules)
    if (point <= rule.from) {
      if (!text.empty()) text += ", ";
      text += rule.key.ends_with('.') ? std::string(rule.key) + "*" : std::string(rule.key);
    }
  return text;
}

}  // namespace

const char* point_name(ProtocolPoint point) {
  switch (point) {
    case ProtocolPoint::Start: return "the start";
    case ProtocolPoint::DuringCompaction: return "compaction";
    case ProtocolPoint::EndOfCompaction: return "the end of compaction";
    case ProtocolPoint::DuringShear: return "shear";
    case ProtocolPoint::PointA: return "point A";
    case ProtocolPoint::DuringFinalStage: return "past point A";
    case ProtocolPoint::Never: return "never";
  }
  return "?";
}

ProtocolPoint matters_from(std::string_view key) {
  for (const KeyRule& rule : kKeyRules)
    if (rule_matches(rule, key)) return rule.from;
  return ProtocolPoint::Start;
}

ProtocolPoint state_point(const ProtocolState& state) {
  if (state.stage == Stage::Compaction)
    return state.next_stage_pending ? ProtocolPoint::EndOfCompaction
                                    : ProtocolPoint::DuringCompaction;
  if (state.stage == Stage::Shear && !state.past_point_a)
    return state.next_stage_pending ? ProtocolPoint::PointA : ProtocolPoint::DuringShear;
  return ProtocolPoint::DuringFinalStage;
}

ProtocolPoint shared_fork_point(const std::vector<std::string>& keys) {
  for (const ProtocolPoint point : kForkPoints)
    if (std::all_of(keys.begin(), keys.end(),
                    [&](const std::string& key) { return point <= matters_from(key); }))
      return point;
  return ProtocolPoint::Start;
}

void check_fork_config(const Config& saved, const Config& wanted, const ProtocolState& state) {
  const ProtocolPoint point = state_point(state);
  const auto before = key_values(saved);
  const auto after = key_values(wanted);
  for (std::size_t k = 0; k < before.size(); ++k)
    if (before[k].second != after[k].second && point > matters_from(before[k].first))
      throw ConfigError(fmt::format(
          "{} = {} differs from the checkpoint's {} = {}, and it cannot change after the state "
          "was saved ({}); only {} may",
          before[k].first, after[k].second, before[k].first, before[k].second, point_name(point),
          allowed_keys(point)));
}

}  // namespace vt
