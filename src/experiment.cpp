#include "vibrotriax/experiment.hpp"

#include <chrono>
#include <cmath>
#include <filesystem>
#include <memory>
#include <numbers>

#include <fmt/format.h>
#include <omp.h>

#include "vibrotriax/diagnostics.hpp"
#include "vibrotriax/integrator.hpp"
#include "vibrotriax/packing.hpp"
#include "vibrotriax/protocol.hpp"
#include "vibrotriax/series_record.hpp"

namespace vt {

namespace {

double degrees(double radians) { return radians * 180.0 / std::numbers::pi; }

}  // namespace

Simulation build_simulation(const Config& c) {
  const std::vector<Sphere> spheres =
      c.particles.initial_file.empty()
          ? random_cloud(c.particles.count, c.particles.radius, c.cell.size,
                         static_cast<std::uint64_t>(c.random.seed))
          : read_packing_csv(c.particles.initial_file, c.cell.size);
  Simulation sim;
  sim.particles.resize(spheres.size());
  for (std::size_t i = 0; i < spheres.size(); ++i) {
    sim.particles.set_sphere(i, spheres[i].position, spheres[i].radius, c.particles.density);
    sim.particles.id[i] = static_cast<std::int64_t>(i);
  }
  sim.cell = Cell::cube(c.cell.size, WallMode::Stress);
  sim.material = {c.particles.young, c.particles.tangential_ratio, c.particles.damping_ratio,
                  c.cell.wall_young};
  sim.servo = {c.servo.stress_damping, c.servo.memory, c.servo.max_velocity,
               c.servo.count_dashpots};
  sim.dt = c.integrator.dt_fraction * critical_time_step(sim.particles, c.particles.young);
  sim.local_damping = c.integrator.local_damping;
  sim.friction = c.particles.compaction_friction;
  sim.wall_friction = c.cell.wall_friction;
  double r_min = INFINITY;
  for (const Sphere& s : spheres) r_min = std::min(r_min, s.radius);
  sim.neighbors = NeighborList(c.integrator.skin * r_min);
  return sim;
}

std::int64_t sample_interval(const Config& c, double dt) {
  if (c.output.sample_every > 0) return c.output.sample_every;
  return std::max<std::int64_t>(1, std::llround(1.0 / (20.0 * c.vibration.frequency * dt)));
}

double RunSummary::particle_steps_per_second() const {
  return wall_seconds > 0 ? static_cast<double>(particles) * static_cast<double>(total_steps) /
                                wall_seconds
                          : 0.0;
}

JsonObject RunSummary::to_json() const {
  JsonObject stages_json;
  for (const StageRecord& s : stages)
    stages_json.add(s.name, JsonObject()
                                .add("steps", s.steps)
                                .add("sim_seconds", s.sim_seconds)
                                .add("wall_seconds", s.wall_seconds));
  JsonObject j;
  j.add("status", status);
  if (!error.empty()) j.add("error", error);
  j.add("code_version", VIBROTRIAX_VERSION)
      .add("particles", particles)
      .add("dt", dt)
      .add("threads", threads)
      .add("vibration", vibration)
      .add("phi_A_deg", phi_a_deg)
      .add("phi_B_deg", phi_b_deg)
      .add("delta_phi_deg", delta_phi_deg)
      .add("sigma_z_A", sigma_z_a)
      .add("sigma_z_B", sigma_z_b)
      .add("eps_z_A", eps_z_a)
      .add("eps_v_A", eps_v_a)
      .add("eps_v_B", eps_v_b)
      .add("delta_eps_v", eps_v_b - eps_v_a)
      .add("compaction_stress_error", compaction_stress_error)
      .add("compaction_unbalanced_force", compaction_unbalanced)
      .add("lateral_stress_mean_shear", lateral_stress_shear)
      .add("lateral_stress_mean_final", lateral_stress_final)
      .add("stages", stages_json)
      .add("total_steps", total_steps)
      .add("wall_seconds", wall_seconds)
      .add("particle_steps_per_second", particle_steps_per_second())
      .add("neighbor_builds", neighbor_builds);
  return j;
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
  s += fmt::format("  lateral stress (time mean): shear {:.1f} Pa, final stage {:.1f} Pa\n",
                   lateral_stress_shear, lateral_stress_final);
  s += fmt::format("  {} steps in {:.2f} s: {:.3g} particle-steps/s\n", total_steps, wall_seconds,
                   particle_steps_per_second());
  return s;
}

RunSummary run_experiment(const Config& config, const RunOptions& options) {
  using Clock = std::chrono::steady_clock;
  const auto run_start = Clock::now();
  Simulation sim = build_simulation(config);
  Protocol protocol(config, sim);
  const double pressure = config.compaction.pressure;
  const std::int64_t every = sample_interval(config, sim.dt);

  RunSummary summary;
  summary.particles = static_cast<std::int64_t>(sim.particles.size());
  summary.dt = sim.dt;
  summary.threads = omp_get_max_threads();
  summary.vibration = config.vibration.enabled;

  std::unique_ptr<SeriesFile> series;
  if (!options.out_dir.empty())
    series = std::make_unique<SeriesFile>(
        (std::filesystem::path(options.out_dir) / "results.h5").string(), series_columns(),
        std::vector<std::pair<std::string, std::string>>{{"config", to_toml(config)},
                                                         {"code_version", VIBROTRIAX_VERSION}});
  auto record = [&] {
    if (series)
      series->append(series_row(sim, protocol.state.phase,
                                measure(sim, protocol.state.reference_length, pressure)));
  };
  auto write_summary = [&] {
    if (!options.out_dir.empty())
      write_file_atomically((std::filesystem::path(options.out_dir) / "summary.json").string(),
                            summary.to_json().dump() + "\n");
  };

  auto stage_label = [&] {
    return protocol.state.past_point_a ? std::string("shear past A")
                                       : std::string(phase_name(protocol.state.phase));
  };
  auto stage_start = Clock::now();
  std::int64_t stage_first_step = sim.step;
  if (options.progress) options.progress->begin(stage_label());
  try {
    record();
    while (!protocol.finished()) {
      const std::string label = stage_label();
      const bool stage_ended = protocol.advance();
      if (stage_ended || sim.step % every == 0) record();
      if (options.progress && (sim.step & 63) == 0) {
        const std::string detail =
            protocol.state.phase == Phase::Compaction
                ? fmt::format("stress error {:.2e}", protocol.last_stress_error())
                : fmt::format("eps_z {:+.5f}  sigma_z {:.0f} Pa",
                              std::log(sim.cell.length(2) / protocol.state.reference_length[2]),
                              sim.cell.stress(2));
        options.progress->update(protocol.progress(), detail);
      }
      if (stage_ended) {
        const auto now = Clock::now();
        summary.stages.push_back({label, sim.step - stage_first_step,
                                  static_cast<double>(sim.step - stage_first_step) * sim.dt,
                                  std::chrono::duration<double>(now - stage_start).count()});
        if (options.progress) {
          options.progress->end(fmt::format("{} steps", sim.step - stage_first_step));
          if (!protocol.finished()) options.progress->begin(stage_label());
        }
        stage_start = now;
        stage_first_step = sim.step;
        if (series) series->flush();
      }
    }
  } catch (const std::exception& e) {
    summary.status = "failed";
    summary.error = e.what();
    summary.total_steps = sim.step;
    summary.wall_seconds = std::chrono::duration<double>(Clock::now() - run_start).count();
    if (series) series->flush();
    write_summary();
    throw;
  }

  const ProtocolState& st = protocol.state;
  summary.compaction_stress_error = st.compaction_stress_error;
  summary.compaction_unbalanced = st.compaction_unbalanced;
  summary.sigma_z_a = st.sigma_z_a;
  summary.eps_z_a = st.eps_z_a;
  summary.eps_v_a = st.eps_v_a;
  summary.sigma_z_b = st.window_sum / static_cast<double>(std::max<std::int64_t>(1, st.window_steps));
  summary.eps_v_b = measure(sim, st.reference_length, pressure).volumetric_strain;
  summary.phi_a_deg = degrees(friction_angle(summary.sigma_z_a, pressure));
  summary.phi_b_deg = degrees(friction_angle(summary.sigma_z_b, pressure));
  summary.delta_phi_deg = summary.phi_b_deg - summary.phi_a_deg;
  summary.lateral_stress_shear = st.lateral_mean_shear;
  summary.lateral_stress_final =
      st.lateral_steps > 0 ? st.lateral_sum / static_cast<double>(st.lateral_steps) : 0.0;
  summary.total_steps = sim.step;
  summary.neighbor_builds = sim.neighbors.builds();
  summary.wall_seconds = std::chrono::duration<double>(Clock::now() - run_start).count();
  if (series) series->flush();
  write_summary();
  return summary;
}

}  // namespace vt
