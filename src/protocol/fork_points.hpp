// At which stage of the protocol each config key starts to matter (docs/model.md section 7),
// in one table read by `run --from-checkpoint` (which keys a saved state
// can still take) and by sweeps (the deepest saved state cases share).
#pragma once

#include <string>
#include <string_view>
#include <vector>

#include "config/config.hpp"
#include "protocol/protocol.hpp"

namespace vt {

// Where the protocol is, in its order; a key of a stage can still change in
// a state saved at or before that stage's start.
enum class ProtocolPoint {
  Start = 0,              // nothing run yet: every key matters
  DuringCompaction = 1,   // the compaction's end criteria still matter
  EndOfCompaction = 2,    // shear.* and particles.friction matter from here
  DuringShear = 3,
  PointA = 4,             // vibration.* matters from here
  DuringFinalStage = 5,
  Never = 6,              // output.*: what is written, not what happens
};

const char* point_name(ProtocolPoint point);

// The point from which `key` (a registry key, "section.field", or a stage's,
// "stage.K.name") matters in a run of `config`'s test program.
ProtocolPoint matters_from(std::string_view key, const Config& config);

// The point a saved protocol state is at.
ProtocolPoint state_point(const ProtocolState& state);

// The stage-end states a case can fork from, deepest first.
inline constexpr ProtocolPoint kForkPoints[] = {ProtocolPoint::PointA,
                                                ProtocolPoint::EndOfCompaction};

// The deepest stage-end state that configs like `config` differing only in
// `keys` share, or Start when they share none.
ProtocolPoint shared_fork_point(const std::vector<std::string>& keys, const Config& config);


// A test program's fork past point A: the index of the last stage that
// configs like `config` differing only in `keys` run alike, when every key
// is a stage's own (stage.K.name) or output.* and that stage ends after
// point A; -1 otherwise (shared_fork_point then says where they fork).
std::int64_t shared_fork_stage(const std::vector<std::string>& keys, const Config& config);

// Throws ConfigError naming the first key that differs between the saved
// and the wanted config but no longer may at the saved state.
void check_fork_config(const Config& saved, const Config& wanted, const ProtocolState& state);

}  // namespace vt
