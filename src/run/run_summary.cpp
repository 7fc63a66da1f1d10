#include "run/run_summary.hpp"

#include <algorithm>
#include <cmath>
#include <numbers>

#include <fmt/format.h>
#include <omp.h>

#include "config/test_program.hpp"
#include "observe/macroscopic.hpp"
#include "run/detail/observation.hpp"

namespace vt {

namespace {

double degrees(double radians) { return radians * 180.0 / std::numbers::pi; }

}  // namespace

namespace {

// Each stage's change of the ledger: the balance at its end less the one at
// its start (the run's start, E_0, for the first).
std::vector<RunSummary::StageEnergy> stage_energies(const RunRecord& record) {
  std::vector<RunSummary::StageEnergy> result;
  EnergyBalance start;
  start.kinetic = record.initial_energy;  // E_0: its split does not matter here
  for (const StageRecord& stage : record.stages) {
    const EnergyBalance& end = stage.energy;
    result.push_back({stage.name, end.ledger.work_boundary - start.ledger.work_boundary,
                      end.kinetic - start.kinetic, end.elastic - start.elastic,
                      end.ledger.dissipated_viscous - start.ledger.dissipated_viscous,
                      end.ledger.dissipated_friction - start.ledger.dissipated_friction,
                      end.ledger.dissipated_damping - start.ledger.dissipated_damping,
                      end.ledger.dissipated_rolling - start.ledger.dissipated_rolling});
    start = end;
  }
  return result;
}

// The vibrated pair's walls move apart by l eps(t) about their distance l
// at A, half of it each: a wall's amplitudes are l eps_a / 2 in
// displacement, omega times that in velocity, omega^2 in acceleration. l
// (`length`) is read at the vibration's end, within the strain amplitude of
// its value at the vibration's start; d is the spheres' mean diameter, rho
// their density, P the confinement.
RunSummary::VibrationVariables vibration_variables(const Config& config, const Simulation& sim,
                                                   double length, const RunRecord& record,
                                                   double contact_strain_a) {
  RunSummary::VibrationVariables v;
  const Config::Vibration& vib = config.vibration;
  const double omega = 2.0 * std::numbers::pi * vib.frequency;
  if (vib.mode == VibrationMode::axial_stress)
    v.strain_amplitude = record.settled.mean(record.settled.strain_amplitude);
  else
    v.strain_amplitude = vib.amplitude / omega;
  const double d = mean_diameter(sim.particles);
  const double pressure = config.compaction.pressure;
  const double rho = config.particles.density;
  const double displacement = 0.5 * length * v.strain_amplitude;
  v.displacement = displacement / d;
  v.velocity = omega * displacement / std::sqrt(pressure / rho);
  v.acceleration = rho * d * omega * omega * displacement / pressure;
  v.over_contact_strain = v.strain_amplitude / contact_strain_a;
  v.cycles = vib.frequency * vib.duration;
  v.dynamic_modulus = record.settled.mean(record.settled.dynamic_modulus);
  v.loss_factor = record.settled.mean(record.settled.loss_factor);
  return v;
}

}  // namespace

RunSummary summarize_progress(const Config& config, const Simulation& sim,
                              const RunRecord& record, double wall_seconds,
                              std::int64_t session_steps) {
  RunSummary summary;
  summary.energy = stage_energies(record);
  for (const RunSummary::StageEnergy& e : summary.energy)
    summary.energy_closure_error_max =
        std::max(summary.energy_closure_error_max, std::abs(e.closure_error()));
  summary.particles = static_cast<std::int64_t>(sim.particles.size());
  summary.grains = grain_statistics(sim.particles.radius);
  summary.dt = sim.dt;
  summary.threads = omp_get_max_threads();
  summary.rolling = sim.material.rolling_friction > 0.0;
  summary.vibration = last_vibration(plan_program(config)) != nullptr;
  summary.stages = record.stages;
  summary.stage_list = !config.stages.empty();
  summary.pressure = config.compaction.pressure;
  summary.total_steps = sim.step;
  summary.wall_seconds = wall_seconds;
  summary.neighbor_builds = sim.neighbors.builds();
  summary.times = sim.times;
  summary.session_steps = session_steps;
  return summary;
}

RunSummary summarize_completed(const Config& config, const Simulation& sim,
                               const ProtocolState& st, const RunRecord& record,
                               double wall_seconds, std::int64_t session_steps) {
  RunSummary summary = summarize_progress(config, sim, record, wall_seconds, session_steps);
  const double pressure = config.compaction.pressure;
  summary.compaction_stress_error = st.compaction_stress_error;
  summary.compaction_unbalanced = st.compaction_unbalanced;
  summary.sigma_z_a = st.sigma_z_a;
  summary.eps_z_a = st.eps_z_a;
  summary.eps_v_a = st.eps_v_a;
  summary.sigma_z_b =
      st.window_sum / static_cast<double>(std::max<std::int64_t>(1, st.window_steps));
  const double window_steps = static_cast<double>(std::max<std::int64_t>(1, st.window_steps));
  // B is the last windowed stage's (the window later stages of a list
  // leave as it was), and eps_v there its value at that stage's end.
  summary.eps_v_b = measure(sim, st.reference_length, pressure).volumetric_strain;
  const std::vector<PlannedStage> program = plan_program(config);
  for (std::size_t k = 0; k < record.stages.size() && k < program.size(); ++k)
    if (program[k].windowed && !config.stages.empty()) summary.eps_v_b = record.stages[k].end.eps_v;
  summary.permanent_axial_strain = st.window_eps_z_sum / window_steps - st.eps_z_a;
  summary.permanent_volumetric_strain = st.window_eps_v_sum / window_steps - st.eps_v_a;
  summary.phi_a_deg = degrees(friction_angle(summary.sigma_z_a, pressure));
  summary.phi_b_deg = degrees(friction_angle(summary.sigma_z_b, pressure));
  summary.delta_phi_deg = summary.phi_b_deg - summary.phi_a_deg;
  // A test program without a windowed stage has no point B.
  if (std::none_of(program.begin(), program.end(), [](const PlannedStage& s) { return s.windowed; }))
    summary.sigma_z_b = summary.eps_v_b = summary.permanent_axial_strain =
        summary.permanent_volumetric_strain = summary.phi_b_deg = summary.delta_phi_deg = NAN;
  summary.lateral_stress_shear = st.lateral_mean_shear;
  summary.lateral_stress_final =
      st.lateral_steps > 0 ? st.lateral_sum / static_cast<double>(st.lateral_steps) : 0.0;
  const double per_sample =
      1.0 / static_cast<double>(std::max<std::int64_t>(1, record.network_window_samples));
  // A value a record lacks (a checkpoint of an older version) is `missing`.
  const auto named = [&](const auto& names, const std::vector<double>& values, double scale,
                         double missing) {
    std::vector<std::pair<std::string, double>> out;
    for (std::size_t k = 0; k < names.size(); ++k)
      out.emplace_back(names[k].first, k < values.size() ? values[k] * scale : missing);
    return out;
  };
  const auto network = network_values(Network{});
  summary.network_a = named(network, record.network_at_a, 1.0, 0.0);
  summary.network_b = named(network, record.network_window_sum, per_sample, 0.0);
  const auto field = field_values(FieldVariables{});
  summary.field_a = named(field, record.field_at_a, 1.0, NAN);
  summary.field_b = named(field, record.field_window_sum, per_sample, NAN);
  // The last vibration's: the one point B and the settled periods are of.
  if (const PlannedStage* vibration = last_vibration(program)) {
    const auto contact_strain =
        std::find_if(summary.field_a.begin(), summary.field_a.end(),
                     [](const auto& entry) { return entry.first == "contact_strain"; });
    // The vibrated pair's distance: at the end of the run, or of a
    // program's last vibration when later stages strain z further.
    const int axis = axis_index(vibration->config.vibration.axis);
    double length = sim.cell.length(axis);
    const auto k = static_cast<std::size_t>(vibration - program.data());
    if (axis == 2 && k < record.stages.size() && std::isfinite(record.stages[k].end.eps_z))
      length = st.reference_length[2] * std::exp(record.stages[k].end.eps_z);
    summary.vibrated =
        vibration_variables(vibration->config, sim, length, record, contact_strain->second);
  }
  return summary;
}

double RunSummary::StageEnergy::closure_error() const {
  if (work_boundary == 0.0) return 0.0;
  return (work_boundary - energy_kinetic - energy_elastic - dissipated_viscous -
          dissipated_friction - dissipated_damping - dissipated_rolling) /
         work_boundary;
}

double RunSummary::particle_steps_per_second() const {
  return wall_seconds > 0 ? static_cast<double>(particles) * static_cast<double>(total_steps) /
                                wall_seconds
                          : 0.0;
}

Json RunSummary::to_json() const {
  Json stages_json = Json::object();
  Json program = Json::array();
  for (const StageRecord& s : stages) {
    Json& entry = stages_json[s.name] = {{"steps", s.steps},
                                         {"sim_seconds", s.sim_seconds},
                                         {"wall_seconds", s.wall_seconds}};
    if (!stage_list) continue;
    // A stage list's analysis names its points by stage: each stage's end,
    // a vibration's windowed point B, a resumed shear's recovery.
    program.push_back(s.name);
    const auto point = [&](const StagePoint& p, const char* suffix) {
      entry[std::string("sigma_z_") + suffix] = p.sigma_z;
      entry[std::string("phi_") + suffix + "_deg"] = degrees(friction_angle(p.sigma_z, pressure));
      entry[std::string("eps_z_") + suffix] = p.eps_z;
      entry[std::string("eps_v_") + suffix] = p.eps_v;
    };
    point(s.end, "end");
    if (!std::isnan(s.window.sigma_z)) point(s.window, "B");
    // Null: the shear ended before sigma_z was back at A's.
    if (!std::isnan(s.recovery_strain))
      entry["recovery_strain"] =
          std::isfinite(s.recovery_strain) ? Json(s.recovery_strain) : Json(nullptr);
  }
  Json j;
  j["status"] = status;
  if (!error.empty()) j["error"] = error;
  if (!stopped_at.empty()) j["stopped_at"] = stopped_at;
  j["code_version"] = VIBROTRIAX_VERSION;
  j["particles"] = particles;
  j["dt"] = dt;
  j["threads"] = threads;
  j["vibration"] = vibration;
  j["phi_A_deg"] = phi_a_deg;
  j["phi_B_deg"] = phi_b_deg;
  j["delta_phi_deg"] = delta_phi_deg;
  j["sigma_z_A"] = sigma_z_a;
  j["sigma_z_B"] = sigma_z_b;
  j["eps_z_A"] = eps_z_a;
  j["eps_v_A"] = eps_v_a;
  j["eps_v_B"] = eps_v_b;
  j["delta_eps_v"] = eps_v_b - eps_v_a;
  j["permanent_axial_strain"] = permanent_axial_strain;
  j["permanent_volumetric_strain"] = permanent_volumetric_strain;
  j["d10_m"] = grains.d10;
  j["d50_m"] = grains.d50;
  j["d60_m"] = grains.d60;
  j["uniformity_coefficient"] = grains.uniformity;
  j["compaction_stress_error"] = compaction_stress_error;
  j["compaction_unbalanced_force"] = compaction_unbalanced;
  j["lateral_stress_mean_shear"] = lateral_stress_shear;
  j["lateral_stress_mean_final"] = lateral_stress_final;
  j["stages"] = stages_json;
  if (stage_list) j["program"] = program;
  for (const auto& [point, values] : {std::pair{"_A", &network_a}, std::pair{"_B", &network_b},
                                      std::pair{"_A", &field_a}, std::pair{"_B", &field_b}})
    for (const auto& [name, value] : *values) j[name + point] = value;
  if (vibration && status == "completed")
    j["vibration_variables"] = {{"strain_amplitude", vibrated.strain_amplitude},
                                {"velocity", vibrated.velocity},
                                {"acceleration", vibrated.acceleration},
                                {"displacement", vibrated.displacement},
                                {"strain_over_contact_strain", vibrated.over_contact_strain},
                                {"cycles", vibrated.cycles},
                                {"dynamic_modulus", vibrated.dynamic_modulus},
                                {"loss_factor", vibrated.loss_factor}};
  Json energy_json = Json::object();
  for (const StageEnergy& e : energy)
    energy_json[e.stage] = {{"work_boundary", e.work_boundary},
                            {"energy_kinetic", e.energy_kinetic},
                            {"energy_elastic", e.energy_elastic},
                            {"dissipated_viscous", e.dissipated_viscous},
                            {"dissipated_friction", e.dissipated_friction},
                            {"dissipated_damping", e.dissipated_damping},
                            {"closure_error", e.closure_error()}};
  if (rolling)
    for (const StageEnergy& e : energy) energy_json[e.stage]["dissipated_rolling"] = e.dissipated_rolling;
  j["energy"] = energy_json;
  j["energy_closure_error_max"] = energy_closure_error_max;
  j["total_steps"] = total_steps;
  j["wall_seconds"] = wall_seconds;
  j["particle_steps_per_second"] = particle_steps_per_second();
  j["neighbor_builds"] = neighbor_builds;
  j["host"] = {{"threads_source", host.threads_source},
               {"wait_policy", host.wait_policy},
               {"threads_tuned", host.threads_tuned},
               {"threads_final", host.threads_final},
               {"thread_switches", host.thread_switches},
               {"oversubscribed_seconds", host.oversubscribed_seconds}};
  Json profile = Json::object();
  for (const auto& [name, seconds] : times.named()) profile[name] = seconds;
  j["profile_seconds"] = profile;
  j["parallel_regions_per_step"] = times.parallel_regions_per_step();
  j["barriers_per_step"] = times.barriers_per_step();
  j["serial_fraction"] = times.serial_fraction();
  return j;
}

std::string RunSummary::profile_text() const {
  const double total = times.total();
  std::string s = fmt::format("  time per stage of the step (this session, {} steps):\n", session_steps);
  for (const auto& [name, seconds] : times.named())
    s += fmt::format("    {:<16} {:>8.3f} s  {:5.1f} %  {:8.1f} ns/particle-step\n", name, seconds,
                     total > 0 ? 100.0 * seconds / total : 0.0,
                     session_steps > 0 ? 1e9 * seconds / (static_cast<double>(session_steps) *
                                                           static_cast<double>(particles))
                                       : 0.0);
  s += fmt::format("    {:.2f} parallel regions and {:.2f} barriers per step, {:.2f} % of the time "
                   "in single-thread sections\n",
                   times.parallel_regions_per_step(), times.barriers_per_step(),
                   100.0 * times.serial_fraction());
  return s;
}

std::string RunSummary::to_text() const {
  std::string s;
  s += fmt::format("{} particles, dt = {:.4g} s, {} thread{}\n", particles, dt, threads,
                   threads == 1 ? "" : "s");
  for (const StageRecord& st : stages)
    s += fmt::format("  {:<12} {:>9} steps  {:>8.4f} s simulated  {:>8.2f} s wall\n", st.name,
                     st.steps, st.sim_seconds, st.wall_seconds);
  s += fmt::format("  compaction: stress error {:.2e}, unbalanced force {:.2e}\n",
                   compaction_stress_error, compaction_unbalanced);
  s += fmt::format("  point A: sigma_z = {:.1f} Pa  phi_A = {:.3f} deg  eps_v = {:.5f}\n",
                   sigma_z_a, phi_a_deg, eps_v_a);
  s += fmt::format("  point B: sigma_z = {:.1f} Pa  phi_B = {:.3f} deg  eps_v = {:.5f} ({})\n",
                   sigma_z_b, phi_b_deg, eps_v_b,
                   vibration ? "windowed mean after vibration" : "windowed mean, no vibration");
  s += fmt::format("  delta_phi = {:+.3f} deg   delta eps_v = {:+.5f}\n", delta_phi_deg,
                   eps_v_b - eps_v_a);
  s += fmt::format("  permanent strain (window mean at B - A): axial {:+.5f}, volumetric {:+.5f}\n",
                   permanent_axial_strain, permanent_volumetric_strain);
  s += fmt::format("  lateral stress (time mean): shear {:.1f} Pa, final stage {:.1f} Pa\n",
                   lateral_stress_shear, lateral_stress_final);
  s += fmt::format("  {} steps in {:.2f} s: {:.3g} particle-steps/s\n", total_steps, wall_seconds,
                   particle_steps_per_second());
  return s;
}

}  // namespace vt
