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

namespace {

// The last fork point before the program's stage `index` (from 0) begins:
// the end of the compaction, or point A once the first shear is behind it.
ProtocolPoint point_before_stage(const std::vector<PlannedStage>& program, std::size_t index) {
  if (index == 0) return ProtocolPoint::Start;
  if (index >= 2 && program[1].ends_at_point_a) return ProtocolPoint::PointA;
  return ProtocolPoint::EndOfCompaction;
}

}  // namespace

ProtocolPoint matters_from(std::string_view key, const Config& config) {
  ProtocolPoint from = ProtocolPoint::Start;
  for (const KeyRule& rule : kKeyRules)
    if (rule_matches(rule, key)) {
      from = rule.from;
      break;
    }
  if (config.stages.empty() || from == ProtocolPoint::Never) return from;
  // A [[stage]] list: a stage's own key matters from that stage's start, a
  // vibration key from the first vibration's.
  const std::vector<PlannedStage> program = plan_program(config);
  if (const std::size_t number = stage_number(key); number > 0)
    return point_before_stage(program, std::min(number - 1, program.size()));
  if (key.starts_with("vibration.")) {
    const auto first = std::find_if(program.begin(), program.end(), [](const PlannedStage& s) {
      return s.kind == StageKind::vibration;
    });
    return point_before_stage(program, static_cast<std::size_t>(first - program.begin()));
  }
  return std::min(from, ProtocolPoint::EndOfCompaction);
}

ProtocolPoint state_point(const ProtocolState& state) {
  if (state.stage_index == 0)
    return state.next_stage_pending ? ProtocolPoint::EndOfCompaction
                                    : ProtocolPoint::DuringCompaction;
  if (state.stage_index == 1 && state.stage == Stage::Shear && !state.past_point_a)
    return state.next_stage_pending ? ProtocolPoint::PointA : ProtocolPoint::DuringShear;
  return ProtocolPoint::DuringFinalStage;
}

ProtocolPoint shared_fork_point(const std::vector<std::string>& keys, const Config& config) {
  for (const ProtocolPoint point : kForkPoints)
    if (std::all_of(keys.begin(), keys.end(),
                    [&](const std::string& key) { return point <= matters_from(key, config); }))
      return point;
  return ProtocolPoint::Start;
}

std::int64_t shared_fork_stage(const std::vector<std::string>& keys, const Config& config) {
  if (config.stages.empty()) return -1;
  std::size_t first_changed = config.stages.size() + 1;  // stage.K: from 1
  for (const std::string& key : keys) {
    if (matters_from(key, config) == ProtocolPoint::Never) continue;
    const std::size_t number = stage_number(key);
    if (number == 0) return -1;
    first_changed = std::min(first_changed, number);
  }
  const std::vector<PlannedStage> program = plan_program(config);
  // The stage before the first one changed, by index; past A only.
  if (first_changed > program.size()) return -1;
  const auto index = static_cast<std::int64_t>(first_changed) - 2;
  const auto point_a = std::find_if(program.begin(), program.end(),
                                    [](const PlannedStage& s) { return s.ends_at_point_a; });
  return point_a != program.end() && index > point_a - program.begin() ? index : -1;
}

void check_fork_config(const Config& saved, const Config& wanted, const ProtocolState& state) {
  const ProtocolPoint point = state_point(state);
  // A stage not yet begun may still change: its own keys, or a stage added.
  // Stage K (from 1) has begun once the state's stage index reaches K - 1.
  const auto may_change = [&](const std::string& key) {
    if (const std::size_t number = stage_number(key); number > 0)
      return !state.finished && number > static_cast<std::size_t>(state.stage_index) + 1;
    return point <= matters_from(key, saved);
  };
  for (const KeyDifference& d : key_differences(saved, wanted))
    if (!may_change(d.key))
      throw ConfigError(fmt::format(
          "{} = {} differs from the checkpoint's {} = {}, and it cannot change after the state "
          "was saved ({}); only {}{} may",
          d.key, d.after, d.key, d.before, point_name(point), allowed_keys(point),
          saved.stages.empty() && wanted.stages.empty() ? "" : " and the keys of stages not begun"));
}

}  // namespace vt
