// The test program (config/test_program.hpp) as a state machine over the
// simulation: by default the three stages of docs/model.md section 5,
// isotropic compaction, monotonic shear to point A, vibration to point B
// (or, without vibration, shear continued past A for as long); or a
// config's [[stage]] list of compactions, shears, vibrations and rests.
#pragma once

#include <array>
#include <cstdint>
#include <vector>

#include "config/config.hpp"
#include "config/test_program.hpp"
#include "engine/simulation.hpp"

namespace vt {

// A stage's kind as the `stage` column of results.h5 and checkpoints have it.
enum class Stage : std::int32_t { Compaction = 1, Shear = 2, Vibration = 3, Rest = 4 };

const char* stage_name(Stage stage);
Stage stage_of(StageKind kind);

// Everything the protocol remembers; part of the run's state.
struct ProtocolState {
  Stage stage = Stage::Compaction;
  // The current stage's place in the program. A checkpoint holds it only
  // where the reference's three stages would not tell it from `stage` and
  // `past_point_a` (reference_stage_index).
  std::int64_t stage_index = 0;
  bool finished = false;                     // the last stage is over
  bool past_point_a = false;                 // the reference's shear past A
  // The current stage ended at the last step (compaction converged, or
  // point A reached); the next one begins with the next step. A checkpoint
  // taken here belongs to the stage that ended, so it can be forked with
  // other parameters for the stages still to come.
  bool next_stage_pending = false;
  std::int64_t stage_start_step = 0;         // step at which the current stage began
  std::array<double, 3> reference_length{};  // L_i, strains are ln(l_i / L_i)
  // Every axis has come within compaction.approach_within of P: the
  // compaction's second cap applies (compaction.approach_max_velocity).
  bool approaching = false;
  // Compaction's end.
  double compaction_stress_error = 0.0;      // max_i |sigma_i - P| / P
  double compaction_unbalanced = 0.0;
  // Point A.
  double sigma_z_a = 0.0, eps_v_a = 0.0, eps_z_a = 0.0;
  // sigma_z as the current vibration began: the mean of an axial_stress
  // vibration (sigma_z at A in the reference's).
  double vibration_sigma_z = 0.0;
  // A shear resumed after a vibration (PlannedStage::recovers): the eps_z
  // it began at, and the strain it took to bring sigma_z back to sigma_z
  // at A (negative: not yet).
  double recovery_from_eps_z = 0.0, recovery_strain = -1.0;
  // Moving window of sigma_z at the end of the last stage (point B), and of
  // eps_z and eps_v (the permanent strains).
  double window_sum = 0.0;
  std::int64_t window_steps = 0;
  double window_eps_z_sum = 0.0, window_eps_v_sum = 0.0;
  // Time averages of the lateral stresses, per stage after compaction.
  double lateral_sum = 0.0;
  std::int64_t lateral_steps = 0;
  double lateral_mean_shear = 0.0;
  // vibration.mode = "axial_stress": the factor on the commanded amplitude
  // that makes the delivered first harmonic the asked one, corrected after
  // each period, and the sums of the period in progress (StressAmplitude).
  struct StressAmplitude {
    double gain = 1.0;
    std::int64_t period = 0;
    double sin_sum = 0.0, cos_sum = 0.0;
    std::int64_t steps = 0;
    bool operator==(const StressAmplitude&) const = default;
  } stress_amplitude;
};

// The stage index the reference's three stages imply: 0 in compaction, 1 in
// the shear to A, 2 after it.
std::int64_t reference_stage_index(const ProtocolState& state);

class Protocol {
 public:
  // Starts the program on a fresh specimen (its compaction).
  Protocol(const Config& config, Simulation& sim);
  // Continues from a saved state; `sim` holds the matching saved system.
  // Throws ConfigError when the state's stage is not in this config's program.
  Protocol(const Config& config, Simulation& sim, const ProtocolState& saved);

  // Advances one step. Returns true when a stage ended at this step
  // (compaction done, a shear's target reached, a timed stage's end).
  bool advance();

  bool finished() const { return state.finished; }
  // Stage progress in [0, 1], or a negative value when unknown (compaction).
  double progress() const;
  // Time since the current stage began, s.
  double stage_time() const;
  double axial_strain_rate() const { return axial_rate_; }  // the current shear's, 1/s
  // Stress error and unbalanced force of the compaction, as last checked.
  double last_stress_error() const { return last_stress_error_; }
  // Whether the state is in the last window of a windowed stage (a point B).
  bool in_point_b_window() const;

  const std::vector<PlannedStage>& program() const { return program_; }
  const PlannedStage& current() const {
    return program_[static_cast<std::size_t>(state.stage_index)];
  }
  // The stage the next step runs in: the next one once the current has
  // ended (next_stage_pending).
  const PlannedStage& upcoming() const;
  // The axis whose walls the current stage's vibration.axis names: 0, 1 or 2.
  int vibration_axis() const { return axis_index(current().config.vibration.axis); }

  ProtocolState state;

 private:
  void begin_stage(std::int64_t index);
  void set_friction(double spheres);
  // Each axis's walls as the stage drives them; a pair that changes mode
  // starts with a fresh servo memory.
  void set_wall_modes();
  void set_strain_increment();
  // After an axial_stress vibration step: the first harmonic of sigma_z -
  // sigma_z at the vibration's start over each period, and the gain
  // corrected from it.
  void track_stress_amplitude();
  // The servo's velocity limit in the current stage (compaction.,
  // shear. or vibration.max_velocity; 0 there: servo.max_velocity).
  double stage_max_velocity() const;
  // After a step of each stage: whether the stage ended with it.
  bool compaction_ended();
  bool shear_target_reached();
  bool timed_stage_ended();
  // The program goes on with its next stage at the next step, or ends.
  bool stage_over();
  double axial_strain() const;  // eps_z, ln(l_z / L_z)

  const Config& config_;
  Simulation& sim_;
  std::vector<PlannedStage> program_;
  double axial_rate_ = 0.0;   // compression-positive eps_dot_z of the current shear, 1/s
  double last_stress_error_ = 1.0;
};

}  // namespace vt
