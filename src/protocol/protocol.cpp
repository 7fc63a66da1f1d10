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
    case Stage::Rest: return "rest";
  }
  return "?";
}

std::int64_t reference_stage_index(const ProtocolState& state) {
  if (state.stage == Stage::Compaction) return 0;
  return state.stage == Stage::Shear && !state.past_point_a ? 1 : 2;
}

Stage stage_of(StageKind kind) {
  switch (kind) {
    case StageKind::compaction: return Stage::Compaction;
    case StageKind::shear: return Stage::Shear;
    case StageKind::vibration: return Stage::Vibration;
    case StageKind::rest: return Stage::Rest;
  }
  return Stage::Compaction;
}

namespace {

double axial_rate_of(const Config& config, const Particles& particles) {
  return shear_strain_rate(config, inertial_radius(config, particles));
}

}  // namespace

Protocol::Protocol(const Config& config, Simulation& sim)
    : config_(config), sim_(sim), program_(plan_program(config)) {
  for (int axis = 0; axis < 3; ++axis)
    state.reference_length[static_cast<std::size_t>(axis)] = sim.cell.length(axis);
  begin_stage(0);
}

Protocol::Protocol(const Config& config, Simulation& sim, const ProtocolState& saved)
    : state(saved), config_(config), sim_(sim), program_(plan_program(config)) {
  if (state.stage_index < 0 || static_cast<std::size_t>(state.stage_index) >= program_.size() ||
      stage_of(current().kind) != state.stage)
    throw ConfigError(fmt::format(
        "the saved state is in stage {} ({}), which this config's test program ({} stages) does "
        "not have there",
        state.stage_index + 1, stage_name(state.stage), program_.size()));
  axial_rate_ = axial_rate_of(current().config, sim.particles);
}

const PlannedStage& Protocol::upcoming() const {
  const auto next = static_cast<std::size_t>(state.stage_index) + 1;
  return state.next_stage_pending && next < program_.size() ? program_[next] : current();
}

// The spheres' friction of a stage, and the walls' with it under Yade's rule.
void Protocol::set_friction(double spheres) {
  sim_.friction = spheres;
  if (config_.cell.wall_friction_rule == WallFrictionRule::yade)
    sim_.wall_friction = std::min(spheres, config_.cell.wall_friction);
}

// Every stage sets what it drives: its friction, damping and walls, and
// the statistics it keeps. A value a stage sets to what it already was
// leaves the state's bits as they were, so the reference's stages run as
// they always have.
void Protocol::begin_stage(std::int64_t index) {
  const PlannedStage& previous = current();
  const bool after_point_a = index > 0 && previous.ends_at_point_a;
  state.stage_index = index;
  const PlannedStage& stage = current();
  const Config& c = stage.config;
  state.stage = stage_of(stage.kind);
  state.stage_start_step = sim_.step;
  axial_rate_ = axial_rate_of(c, sim_.particles);
  // The strains count from the end of the compaction.
  if (index == 1)
    for (int axis = 0; axis < 3; ++axis)
      state.reference_length[static_cast<std::size_t>(axis)] = sim_.cell.length(axis);
  // Friction switches for the existing contacts too: the kernel applies
  // the current coefficient to every slot.
  set_friction(stage.kind == StageKind::compaction ? c.particles.compaction_friction
                                                   : c.particles.friction);
  sim_.local_damping = c.integrator.local_damping;
  sim_.strain_increment.fill(0.0);
  if (stage.kind == StageKind::compaction) sim_.target_stress.fill(c.compaction.pressure);
  // The lateral stresses' means: the first shear's, then the latest stage's.
  if (after_point_a)
    state.lateral_mean_shear = state.lateral_steps > 0
                                   ? state.lateral_sum / static_cast<double>(state.lateral_steps)
                                   : 0.0;
  state.lateral_sum = 0.0;
  state.lateral_steps = 0;
  if (stage.windowed) {
    state.window_sum = 0.0;
    state.window_steps = 0;
    state.window_eps_z_sum = 0.0;
    state.window_eps_v_sum = 0.0;
  }
  state.past_point_a = stage.kind == StageKind::shear && !stage.ends_by_strain();
  // A shear resumed after a vibration: how far it goes before sigma_z is
  // back at A's.
  state.recovery_from_eps_z = stage.recovers ? axial_strain() : 0.0;
  state.recovery_strain = -1.0;
  // The monotonic rate is imposed exactly; a vibration may lag as Yade's.
  sim_.strain_lag = stage.kind == StageKind::vibration ? c.vibration.strain_damping : 0.0;
  if (stage.kind == StageKind::vibration) {
    state.vibration_sigma_z = sim_.cell.stress(2);
    state.stress_amplitude = {};
  }
  set_wall_modes();
}

// Compaction: every pair at P. Shear: the z pair at the shear's rate, the
// lateral pairs at P. Vibration: the vibrated pair strained (or, in
// axial_stress mode, the z pair stress-controlled about sigma_z at the
// vibration's start, its target set here), the z pair held while another
// pair vibrates, the others at P. Rest: the z pair held, the lateral pairs
// at P.
void Protocol::set_wall_modes() {
  const PlannedStage& stage = current();
  const Config::Vibration& vibration = stage.config.vibration;
  std::array<WallMode, 3> modes{WallMode::Stress, WallMode::Stress, WallMode::Stress};
  if (stage.kind == StageKind::shear) modes[2] = WallMode::StrainRate;
  if (stage.kind == StageKind::rest) modes[2] = WallMode::Fixed;
  if (stage.kind == StageKind::vibration && vibration.mode != VibrationMode::axial_stress) {
    modes[2] = WallMode::Fixed;
    modes[static_cast<std::size_t>(axis_index(vibration.axis))] = WallMode::StrainRate;
  }
  if (stage.kind == StageKind::vibration && vibration.mode == VibrationMode::axial_stress)
    sim_.target_stress[2] = state.vibration_sigma_z;
  for (int axis = 0; axis < 3; ++axis) {
    const WallMode mode = modes[static_cast<std::size_t>(axis)];
    for (const std::size_t w : {Cell::low_wall(axis), Cell::high_wall(axis)}) {
      Wall& wall = sim_.cell.walls[w];
      if (wall.mode == mode) continue;
      wall.mode = mode;
      wall.translation = 0.0;  // a fresh servo memory
    }
  }
}

double Protocol::axial_strain() const {
  return std::log(sim_.cell.length(2) / state.reference_length[2]);
}

double Protocol::stage_time() const {
  return static_cast<double>(sim_.step - state.stage_start_step) * sim_.dt;
}

double Protocol::progress() const {
  if (state.finished) return 1.0;
  const PlannedStage& stage = current();
  if (stage.ends_by_strain()) {
    // From the target of the shear before it (0 for the first) to its own.
    const auto earlier = std::make_reverse_iterator(program_.begin() + state.stage_index);
    const auto before = std::find_if(earlier, program_.rend(),
                                     [](const PlannedStage& s) { return s.ends_by_strain(); });
    const double from = before == program_.rend() ? 0.0 : before->config.shear.axial_strain;
    const double target = stage.config.shear.axial_strain;
    return std::clamp((-axial_strain() - from) / (target - from), 0.0, 1.0);
  }
  return stage.duration > 0.0 ? std::clamp(stage_time() / stage.duration, 0.0, 1.0) : -1.0;
}

bool Protocol::advance() {
  if (state.next_stage_pending) {
    state.next_stage_pending = false;
    begin_stage(state.stage_index + 1);
  }
  set_strain_increment();
  sim_.servo.max_velocity = stage_max_velocity();
  sim_.advance_one_step();
  const PlannedStage& stage = current();
  if (stage.kind == StageKind::compaction) return compaction_ended();
  if (stage.kind == StageKind::vibration &&
      stage.config.vibration.mode == VibrationMode::axial_stress)
    track_stress_amplitude();
  state.lateral_sum += 0.5 * (sim_.cell.stress(0) + sim_.cell.stress(1));
  ++state.lateral_steps;
  return stage.ends_by_strain() ? shear_target_reached() : timed_stage_ended();
}

double Protocol::stage_max_velocity() const {
  const Config& c = current().config;
  double limit = state.approaching ? c.compaction.approach_max_velocity : c.compaction.max_velocity;
  if (state.stage == Stage::Shear || state.stage == Stage::Rest) limit = c.shear.max_velocity;
  if (state.stage == Stage::Vibration) limit = c.vibration.max_velocity;
  return limit > 0.0 ? limit : c.servo.max_velocity;
}

// The axial strain of this step, integrated exactly over [t, t + dt].
void Protocol::set_strain_increment() {
  const double dt = sim_.dt;
  const Config::Vibration& vibration = current().config.vibration;
  if (state.stage == Stage::Shear) {
    sim_.strain_increment[2] = axial_rate_ * dt;
  } else if (state.stage == Stage::Vibration) {
    const double omega = 2.0 * std::numbers::pi * vibration.frequency;
    const double t0 = stage_time();
    if (vibration.mode == VibrationMode::axial_stress) {
      // The target at the step's start, where its forces are measured.
      sim_.target_stress[2] = state.vibration_sigma_z + state.stress_amplitude.gain *
                                                            vibration.stress_amplitude *
                                                            std::sin(omega * t0);
    } else {
      // A pulse is the law's first period: the step's part of it, exactly.
      const double period = 1.0 / vibration.frequency;
      const bool pulse = vibration.mode == VibrationMode::pulse;
      const double from = pulse ? std::min(t0, period) : t0;
      const double to = pulse ? std::min(t0 + dt, period) : t0 + dt;
      sim_.strain_increment[static_cast<std::size_t>(axis_index(vibration.axis))] =
          vibration.amplitude / omega * (std::cos(omega * from) - std::cos(omega * to));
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
  const Config::Vibration& vibration = current().config.vibration;
  const double frequency = vibration.frequency;
  const double t0 = stage_time() - sim_.dt;  // the step's start
  const auto period = static_cast<std::int64_t>(std::floor(t0 * frequency + 1e-9));
  if (period != a.period) {
    const double n = static_cast<double>(a.steps);
    const double delivered = n > 0.0 ? 2.0 / n * std::hypot(a.sin_sum, a.cos_sum) : 0.0;
    const double asked = vibration.stress_amplitude;
    if (delivered > 0.0 && asked > 0.0)
      a.gain = std::clamp(a.gain * asked / delivered, 0.5, 3.0);
    a.period = period;
    a.sin_sum = a.cos_sum = 0.0;
    a.steps = 0;
  }
  const double phase = 2.0 * std::numbers::pi * frequency * t0;
  const double swing = sim_.cell.stress(2) - state.vibration_sigma_z;
  a.sin_sum += swing * std::sin(phase);
  a.cos_sum += swing * std::cos(phase);
  ++a.steps;
}

bool Protocol::compaction_ended() {
  const Config::Compaction& compaction = current().config.compaction;
  const double pressure = compaction.pressure;
  double error = 0.0;
  for (int k = 0; k < 3; ++k)
    error = std::max(error, std::abs(sim_.cell.stress(k) - pressure) / pressure);
  last_stress_error_ = error;
  // Latched, as a script's second stage: the cap stays low to the end.
  if (compaction.approach_max_velocity > 0.0 && error < compaction.approach_within)
    state.approaching = true;
  if (error < compaction.stress_tolerance) {
    const double unbalanced = unbalanced_force(sim_);
    if (unbalanced < compaction.unbalanced_tolerance) {
      state.compaction_stress_error = error;
      state.compaction_unbalanced = unbalanced;
      return stage_over();
    }
  }
  if (stage_time() > compaction.max_time)
    throw std::runtime_error(fmt::format(
        "compaction did not converge within compaction.max_time = {} s: stress error {:.3g} "
        "(tolerance {}), unbalanced force {:.3g} (tolerance {})",
        compaction.max_time, error, compaction.stress_tolerance, unbalanced_force(sim_),
        compaction.unbalanced_tolerance));
  return false;
}

bool Protocol::stage_over() {
  if (static_cast<std::size_t>(state.stage_index) + 1 == program_.size())
    state.finished = true;
  else
    state.next_stage_pending = true;
  return true;
}

bool Protocol::in_point_b_window() const {
  const PlannedStage& stage = current();
  if (!stage.windowed) return false;
  const double window = stage.config.vibration.window_periods / stage.config.vibration.frequency;
  return stage_time() > stage.duration - window;
}

// A vibration's or a rest's end, and the window of a point B.
bool Protocol::timed_stage_ended() {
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
      static_cast<std::int64_t>(std::llround(current().duration / sim_.dt)))
    return stage_over();
  return false;
}

// A shear's target strain; the first shear's end is point A.
bool Protocol::shear_target_reached() {
  const double eps_z = axial_strain();
  if (current().recovers && state.recovery_strain < 0.0 && sim_.cell.stress(2) >= state.sigma_z_a)
    state.recovery_strain = state.recovery_from_eps_z - eps_z;
  if (!(-eps_z >= current().config.shear.axial_strain)) return false;
  if (current().ends_at_point_a) {
    const Macroscopic d = measure(sim_, state.reference_length, config_.compaction.pressure);
    state.sigma_z_a = d.stress[2];
    state.eps_v_a = d.volumetric_strain;
    state.eps_z_a = eps_z;
  }
  return stage_over();
}

}  // namespace vt
