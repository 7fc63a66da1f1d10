// The test program: the stages a run goes through, in order, each with the
// config it runs with. A config's [[stage]] list, or the reference's three
// stages (docs/model.md section 5): compaction, shear to point A, then
// vibration (or, with vibration.enabled = false, shear continued past A).
#pragma once

#include <cstddef>
#include <string>
#include <string_view>
#include <vector>

#include "config/config.hpp"

namespace vt {

struct PlannedStage {
  StageKind kind = StageKind::compaction;
  // The sections' keys as this stage has them: the config's, with the
  // stage's own keys applied (stages empty).
  Config config;
  // s: how long a vibration or a rest lasts (a vibration's `periods` over
  // its frequency), and the reference's shear past A; 0: the stage ends by
  // its criterion (a compaction's convergence, a shear's target strain).
  double duration = 0.0;
  // Its name in records, checkpoints and messages: the kind, numbered from
  // the second of a kind on ("shear 2"); the reference's "shear past A".
  std::string label;
  // Whether its last vibration.window_periods make a point (B): a
  // vibration, or the reference's shear past A.
  bool windowed = false;
  // The first shear ends at point A.
  bool ends_at_point_a = false;
  // A shear resumed after a vibration, with a shear before that vibration:
  // it records the strain it takes to bring sigma_z back to A's.
  bool recovers = false;
  // Where the config gave it ("file.toml:12: stage 3"); empty for the
  // reference's stages.
  std::string where{};

  // A shear to its target strain (the others end by time or convergence).
  bool ends_by_strain() const { return kind == StageKind::shear && duration == 0.0; }
};

// The config's test program, every stage checked (ConfigError naming the
// stage, its key, the file and the line).
std::vector<PlannedStage> plan_program(const Config& config);

// "stage.K.name": K, from 1; 0 for any other key (and for a K of more
// than six digits).
std::size_t stage_number(std::string_view key);

// The program's last vibration, the one a run's point B is of; null
// when it has none.
const PlannedStage* last_vibration(const std::vector<PlannedStage>& program);

// The checkpoint written when the program's stage `index` ends (without
// ".h5"): end-compaction, point-A (the first shear), final (the last
// stage), and end-<label> between them ("end-vibration-2").
std::string stage_end_checkpoint(const std::vector<PlannedStage>& program, std::size_t index);

// The keys a stage of `kind` takes, by their names in the stage, for
// messages and docs ("amplitude, frequency, ...").
std::string stage_keys_text(StageKind kind);

// The section key a stage key of this name sets in a stage of `kind`
// ("amplitude": "vibration.amplitude"; a shear's "friction":
// "particles.friction", a compaction's "particles.compaction_friction"),
// for its unit, type and description in tables; empty for a stage's own key
// (`periods`, a rest's `duration`) and a name the kind does not take.
std::string_view stage_key_section_key(StageKind kind, std::string_view name);

}  // namespace vt
