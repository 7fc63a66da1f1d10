// The three-stage protocol of docs/model.md section 5 as a state machine over the simulation:
// isotropic compaction, monotonic shear to point A, vibration to point B (or,
// without vibration, shear continued past A for as long).
#pragma once

#include <array>
#include <cstdint>

#include "config/config.hpp"
#include "engine/simulation.hpp"

namespace vt {

enum class Stage : std::int32_t { Compaction = 1, Shear = 2, Vibration = 3 };

const char* stage_name(Stage stage);

// Everything the protocol remembers; part of the run's state.
struct ProtocolState {
  Stage stage = Stage::Compaction;
  bool finished = false;                     // the last stage is over
  bool past_point_a = false;                 // shear continued without vibration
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

class Protocol {
 public:
  // Starts the protocol on a fresh specimen (compaction).
  Protocol(const Config& config, Simulation& sim);
  // Continues from a saved state; `sim` holds the matching saved system.
  Protocol(const Config& config, Simulation& sim, const ProtocolState& saved);

  // Advances one step. Returns true when a stage ended at this step
  // (compaction done, point A reached, or the run finished).
  bool advance();

  bool finished() const { return state.finished; }
  // Stage progress in [0, 1], or a negative value when unknown (compaction).
  double progress() const;
  // Time since the current stage began, s.
  double stage_time() const;
  double axial_strain_rate() const { return axial_rate_; }
  double vibration_period() const { return 1.0 / config_.vibration.frequency; }
  // The axis whose walls vibration.axis names: 0, 1 or 2.
  int vibration_axis() const { return vibration_axis_; }
  // Stress error and unbalanced force of the compaction, as last checked.
  double last_stress_error() const { return last_stress_error_; }
  // Whether the state is in the final stage's last window (point B's).
  bool in_point_b_window() const;

  ProtocolState state;

 private:
  void set_friction(double spheres);
  void begin_compaction();
  void begin_shear();
  void begin_final_stage();   // vibration, or shear past point A
  void begin_vibration();
  void set_strain_increment();
  // After an axial_stress vibration step: the first harmonic of sigma_z -
  // sigma_z,A over each period, and the gain corrected from it.
  void track_stress_amplitude();
  // The servo's velocity limit in the current stage (compaction.,
  // shear. or vibration.max_velocity; 0 there: servo.max_velocity).
  double stage_max_velocity() const;
  // After a step of each stage: whether the stage ended with it.
  bool compaction_ended();
  bool point_a_reached();
  bool final_stage_ended();
  double stage_duration() const;

  const Config& config_;
  Simulation& sim_;
  double axial_rate_ = 0.0;   // compression-positive eps_dot_z of the shear, 1/s
  int vibration_axis_ = 2;
  double last_stress_error_ = 1.0;
};

}  // namespace vt
