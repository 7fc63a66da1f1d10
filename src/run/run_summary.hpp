// What a run reports at its end (summary.json and the printed summary):
// points A and B, the compaction's end, the stages, the speed.
#pragma once

#include <cmath>
#include <cstdint>
#include <utility>
#include <string>
#include <vector>

#include "config/config.hpp"
#include "engine/simulation.hpp"
#include "io/json.hpp"
#include "protocol/protocol.hpp"
#include "protocol/run_record.hpp"
#include "setup/grain_sizes.hpp"

namespace vt {

struct RunSummary {
  std::string status = "completed";     // or "failed", or "stopped" (at stopped_at)
  std::string error;
  std::string stopped_at;
  std::int64_t particles = 0;
  double dt = 0.0;
  int threads = 1;
  bool vibration = true;
  double phi_a_deg = 0, phi_b_deg = 0, delta_phi_deg = 0;
  double sigma_z_a = 0, sigma_z_b = 0;
  double eps_z_a = 0, eps_v_a = 0, eps_v_b = 0;
  double compaction_stress_error = 0, compaction_unbalanced = 0;
  double lateral_stress_shear = 0, lateral_stress_final = 0;  // time averages, Pa
  // Window means at B less the values at A: what a cyclic test accumulates.
  double permanent_axial_strain = 0, permanent_volumetric_strain = 0;
  GrainStatistics grains;               // of the spheres made
  std::vector<StageRecord> stages;
  bool stage_list = false;              // a [[stage]] list: its stages' points are reported
  double pressure = 0.0;                // P, Pa, for the stages' friction angles
  // The contact network at A and as window means at B (network_values),
  // and the field's variables (field_values; NaN where a checkpoint of an
  // older version did not record them).
  std::vector<std::pair<std::string, double>> network_a, network_b, field_a, field_b;
  // The vibration in the field's dimensionless variables (docs/studies.md,
  // "What controls the weakening"); with vibration only.
  struct VibrationVariables {
    double strain_amplitude = NAN;      // A_v / omega, or the delivered one (axial_stress)
    double velocity = NAN;              // peak wall velocity / sqrt(P / rho)
    double acceleration = NAN;          // rho d peak wall acceleration / P
    double displacement = NAN;          // wall displacement amplitude / d
    double over_contact_strain = NAN;   // strain amplitude / contact strain at A
    double cycles = NAN;                // f_v x vibration.duration: the periods it lasted
    // The settled periods' (third on) means: secant modulus (Pa), loss factor.
    double dynamic_modulus = NAN, loss_factor = NAN;
  };
  VibrationVariables vibrated;
  // Each stage's change of every ledger term, J, and its closure error.
  struct StageEnergy {
    std::string stage;
    double work_boundary = 0, energy_kinetic = 0, energy_elastic = 0;
    double dissipated_viscous = 0, dissipated_friction = 0, dissipated_damping = 0;
    double dissipated_rolling = 0;
    double closure_error() const;  // relative to the stage's work, 0 without work
  };
  std::vector<StageEnergy> energy;
  bool rolling = false;                 // the run has rolling resistance (its ledger term)
  double energy_closure_error_max = 0.0;  // over the stages, in size
  std::int64_t total_steps = 0;
  double wall_seconds = 0.0;
  std::int64_t neighbor_builds = 0;
  StageTimes times;                     // this session's step breakdown
  // What the machine did to this session: where the thread count came
  // from, how the threads waited, what the tuner chose. summary.json's
  // "host", which compares with nothing of another run.
  struct Host {
    std::string threads_source, wait_policy;
    bool threads_tuned = false;
    int threads_final = 1, thread_switches = 0;
    double oversubscribed_seconds = 0.0;
  };
  Host host;
  std::int64_t session_steps = 0;       // steps run in this session

  double particle_steps_per_second() const;
  Json to_json() const;
  std::string to_text() const;
  std::string profile_text() const;     // the step breakdown, for --profile
};

// The run as it stands: identity, stages and speed. `wall_seconds` is the
// whole run's so far, `session_steps` those of this session.
RunSummary summarize_progress(const Config& config, const Simulation& sim,
                              const RunRecord& record, double wall_seconds,
                              std::int64_t session_steps);

// A finished run: the above and points A and B from the protocol's state.
RunSummary summarize_completed(const Config& config, const Simulation& sim,
                               const ProtocolState& state, const RunRecord& record,
                               double wall_seconds, std::int64_t session_steps);

}  // namespace vt
