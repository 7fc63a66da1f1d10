#include "protocol/protocol.hpp"

#include <algorithm>
#include <cmath>
#include <numbers>
#include <stdexcept>

#include <fmt/format.h>

#include "observe/macroscopic.hpp"
#include "setup/specimen.hpp"

namespace vt {

const char* stage_name(Stage stage) {
  switch (stage) {
    case Stage::Compaction: return "compaction";
    case Stage::Shear: return "shear";
    case Stage::Vibration: return "vibration";
  }
  return "?";
}

Protocol::Protocol(const Config& config, Simulation& sim)
    : config_(config),
      sim_(sim),
      axial_rate_(shear_strain_rate(config, inertial_radius(config, sim.particles))),
      vibration_axis_(axis_index(config.vibration.axis)) {
  for (int axis = 0; axis < 3; ++axis)
    state.reference_length[static_cast<std::size_t>(axis)] = sim.cell.length(axis);
  begin_compaction();
}

Protocol::Protocol(const Config& config, Simulation& sim, const ProtocolState& saved)
    : state(saved),
      config_(config),
      sim_(sim),
      axial_rate_(shear_strain_rate(config, inertial_radius(config, sim.particles))),
      vibration_axis_(axis_index(config.vibration.axis)) {}

// The spheres' friction of a stage, and the walls' with it under Yade's rule.
void Protocol::set_friction(double spheres) {
  sim_.friction = spheres;
  if (config_.cell.wall_friction_rule == WallFrictionRule::yade)
    sim_.wall_friction = std::min(spheres, config_.cell.wall_friction);
}

void Protocol::begin_compaction() {
  state.stage = Stage::Compaction;
  state.stage_start_step = sim_.step;
  set_friction(config_.particles.compaction_friction);
  for (Wall& w : sim_.cell.walls) w.mode = WallMode::Stress;
  sim_.target_stress.fill(config_.compaction.pressure);
  sim_.strain_increment.fill(0.0);
}

void Protocol::begin_shear() {
  state.stage = Stage::Shear;
  state.stage_start_step = sim_.step;
  for (int axis = 0; axis < 3; ++axis)
    state.reference_length[static_cast<std::size_t>(axis)] = sim_.cell.length(axis);
  // Friction switches on for the existing contacts too: the kernel applies
  // the current coefficient to every slot.
  set_friction(config_.particles.friction);
  for (const std::size_t w : {Cell::low_wall(2), Cell::high_wall(2)}) {
    sim_.cell.walls[w].mode = WallMode::StrainRate;
    sim_.cell.walls[w].translation = 0.0;
  }
  sim_.strain_lag = 0.0;  // the monotonic rate is imposed exactly
}

void Protocol::begin_final_stage() {
  state.stage_start_step = sim_.step;
  state.window_sum = 0.0;
  state.window_steps = 0;
  state.window_eps_z_sum = 0.0;
  state.window_eps_v_sum = 0.0;
  state.lateral_mean_shear =
      state.lateral_steps > 0 ? state.lateral_sum / static_cast<double>(state.lateral_steps) : 0.0;
  state.lateral_sum = 0.0;
  state.lateral_steps = 0;
  if (config_.vibration.enabled) {
    state.stage = Stage::Vibration;
    sim_.strain_lag = config_.vibration.strain_damping;
    begin_vibration();
  } else {
    state.past_point_a = true;
  }
}

// The walls of the vibration. The z walls leave the shear's strain rate:
// they are stress-controlled about sigma_z at A (axial_stress), or hold
// their point-A position while another pair vibrates; the other lateral
// pair keeps P.
void Protocol::begin_vibration() {
  sim_.strain_increment[2] = 0.0;
  auto set_pair = [&](int axis, WallMode mode) {
    for (const std::size_t w : {Cell::low_wall(axis), Cell::high_wall(axis)}) {
      sim_.cell.walls[w].mode = mode;
      sim_.cell.walls[w].translation = 0.0;  // a fresh servo memory
    }
  };
  if (config_.vibration.mode == VibrationMode::axial_stress) {
    set_pair(2, WallMode::Stress);
    sim_.target_stress[2] = state.sigma_z_a;
  } else if (vibration_axis_ != 2) {
    set_pair(2, WallMode::Fixed);
    set_pair(vibration_axis_, WallMode::StrainRate);
  }
}

double Protocol::stage_time() const {
  return static_cast<double>(sim_.step - state.stage_start_step) * sim_.dt;
}

double Protocol::stage_duration() const {
  switch (state.stage) {
    case Stage::Shear:
      return state.past_point_a ? config_.vibration.duration
                                : config_.shear.axial_strain / axial_rate_;
    case Stage::Vibration: return config_.vibration.duration;
    default: return -1.0;
  }
}

double Protocol::progress() const {
  if (state.finished) return 1.0;
  if (state.stage == Stage::Shear && !state.past_point_a)
    return std::clamp(-std::log(sim_.cell.length(2) / state.reference_length[2]) /
                          config_.shear.axial_strain, 0.0, 1.0);
  const double duration = stage_duration();
  return duration > 0.0 ? std::clamp(stage_time() / duration, 0.0, 1.0) : -1.0;
}

bool Protocol::advance() {
  if (state.next_stage_pending) {
    state.next_stage_pending = false;
    if (state.stage == Stage::Compaction)
      begin_shear();
    else
      begin_final_stage();
  }
  set_strain_increment();
  sim_.servo.max_velocity = stage_max_velocity();
  sim_.advance_one_step();
  if (state.stage == Stage::Compaction) return compaction_ended();
  if (state.stage == Stage::Vibration && config_.vibration.mode == VibrationMode::axial_stress)
    track_stress_amplitude();
  state.lateral_sum += 0.5 * (sim_.cell.stress(0) + sim_.cell.stress(1));
  ++state.lateral_steps;
  return state.stage == Stage::Vibration || state.past_point_a ? final_stage_ended()
                                                               : point_a_reached();
}

double Protocol::stage_max_velocity() const {
  double stage = state.approaching ? config_.compaction.approach_max_velocity
                                   : config_.compaction.max_velocity;
  if (state.stage == Stage::Shear) stage = config_.shear.max_velocity;
  if (state.stage == Stage::Vibration) stage = config_.vibration.max_velocity;
  return stage > 0.0 ? stage : config_.servo.max_velocity;
}

// The axial strain of this step, integrated exactly over [t, t + dt].
void Protocol::set_strain_increment() {
  const double dt = sim_.dt;
  if (state.stage == Stage::Shear) {
    sim_.strain_increment[2] = axial_rate_ * dt;
  } else if (state.stage == Stage::Vibration) {
    const double omega = 2.0 * std::numbers::pi * config_.vibration.frequency;
    const double t0 = stage_time();
    if (config_.vibration.mode == VibrationMode::axial_stress) {
      // The target at the step's start, where its forces are measured.
      sim_.target_stress[2] =
          state.sigma_z_a + state.stress_amplitude.gain * config_.vibration.stress_amplitude *
                                std::sin(omega * t0);
    } else {
      // A pulse is the law's first period: the step's part of it, exactly.
      const double period = 1.0 / config_.vibration.frequency;
      const bool pulse = config_.vibration.mode == VibrationMode::pulse;
      const double from = pulse ? std::min(t0, period) : t0;
      const double to = pulse ? std::min(t0 + dt, period) : t0 + dt;
      sim_.strain_increment[static_cast<std::size_t>(vibration_axis_)] =
          config_.vibration.amplitude / omega * (std::cos(omega * from) - std::cos(omega * to));
    }
  }
}

// The stress servo follows a moving target with a lag that shrinks its
// swing (about 0.87 of it at 125 Hz on the reference): each period's
// delivered first harmonic, the discrete Fourier coefficient of sigma_z -
// sigma_z,A at f_v over the period's steps (its forces at the step's start,
// as the target), scales the commanded amplitude for the next period by
// asked / delivered. A per-period correction rather than a feed-forward of
// the target's rate: the servo's gain is the walls' contact stiffness, not
// the specimen's, so the rate a target needs is not known ahead.
void Protocol::track_stress_amplitude() {
  ProtocolState::StressAmplitude& a = state.stress_amplitude;
  const double frequency = config_.vibration.frequency;
  const double t0 = stage_time() - sim_.dt;  // the step's start
  const auto period = static_cast<std::int64_t>(std::floor(t0 * frequency + 1e-9));
  if (period != a.period) {
    const double n = static_cast<double>(a.steps);
    const double delivered = n > 0.0 ? 2.0 / n * std::hypot(a.sin_sum, a.cos_sum) : 0.0;
    const double asked = config_.vibration.stress_amplitude;
    if (delivered > 0.0 && asked > 0.0)
      a.gain = std::clamp(a.gain * asked / delivered, 0.5, 3.0);
    a.period = period;
    a.sin_sum = a.cos_sum = 0.0;
    a.steps = 0;
  }
  const double phase = 2.0 * std::numbers::pi * frequency * t0;
  const double swing = sim_.cell.stress(2) - state.sigma_z_a;
  a.sin_sum += swing * std::sin(phase);
  a.cos_sum += swing * std::cos(phase);
  ++a.steps;
}

bool Protocol::compaction_ended() {
  const double pressure = config_.compaction.pressure;
  double error = 0.0;
  for (int k = 0; k < 3; ++k)
    error = std::max(error, std::abs(sim_.cell.stress(k) - pressure) / pressure);
  last_stress_error_ = error;
  // Latched, as a script's second stage: the cap stays low to the end.
  if (config_.compaction.approach_max_velocity > 0.0 && error < config_.compaction.approach_within)
    state.approaching = true;
  if (error < config_.compaction.stress_tolerance) {
    const double unbalanced = unbalanced_force(sim_);
    if (unbalanced < config_.compaction.unbalanced_tolerance) {
      state.compaction_stress_error = error;
      state.compaction_unbalanced = unbalanced;
      state.next_stage_pending = true;
      return true;
    }
  }
  if (stage_time() > config_.compaction.max_time)
    throw std::runtime_error(fmt::format(
        "compaction did not converge within compaction.max_time = {} s: stress error {:.3g} "
        "(tolerance {}), unbalanced force {:.3g} (tolerance {})",
        config_.compaction.max_time, error, config_.compaction.stress_tolerance,
        unbalanced_force(sim_), config_.compaction.unbalanced_tolerance));
  return false;
}

bool Protocol::in_point_b_window() const {
  if (!(state.stage == Stage::Vibration || state.past_point_a)) return false;
  const double window = config_.vibration.window_periods / config_.vibration.frequency;
  return stage_time() > stage_duration() - window;
}

// The window of point B, and the end of the run.
bool Protocol::final_stage_ended() {
  const double duration = stage_duration();
  if (in_point_b_window()) {
    state.window_sum += sim_.cell.stress(2);
    ++state.window_steps;
    double eps_v = 0.0;
    for (int axis = 0; axis < 3; ++axis) {
      const double eps = std::log(sim_.cell.length(axis) /
                                  state.reference_length[static_cast<std::size_t>(axis)]);
      if (axis == 2) state.window_eps_z_sum += eps;
      eps_v += eps;
    }
    state.window_eps_v_sum += eps_v;
  }
  // Compare step counts, not accumulated times, so the end is exact.
  if (sim_.step - state.stage_start_step >=
      static_cast<std::int64_t>(std::llround(duration / sim_.dt))) {
    state.finished = true;
    return true;
  }
  return false;
}

bool Protocol::point_a_reached() {
  const double eps_z = std::log(sim_.cell.length(2) / state.reference_length[2]);
  if (!(-eps_z >= config_.shear.axial_strain)) return false;
  const Macroscopic d = measure(sim_, state.reference_length, config_.compaction.pressure);
  state.sigma_z_a = d.stress[2];
  state.eps_v_a = d.volumetric_strain;
  state.eps_z_a = eps_z;
  state.next_stage_pending = true;
  return true;
}

}  // namespace vt
