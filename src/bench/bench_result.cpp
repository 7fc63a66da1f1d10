#include "bench/bench_result.hpp"

#include <fmt/format.h>

namespace vt::cli {

void count_contacts(const Simulation& sim, BenchResult& r) {
  r.pair_slots = static_cast<std::int64_t>(sim.pairs.size());
  for (std::size_t c = 0; c < sim.pairs.size(); ++c) r.pair_contacts += sim.pairs.overlap[c] > 0.0;
  for (std::size_t c = 0; c < sim.wall_contacts.size(); ++c)
    r.wall_contacts += sim.wall_contacts.overlap[c] > 0.0;
}

std::string to_text(const BenchResult& r) {
  std::string s;
  s += fmt::format("bench {}: {} particles ({}), {} thread{}, SIMD {}\n", r.workload, r.particles,
                   r.description, r.threads, r.threads == 1 ? "" : "s", simd_isa());
  s += fmt::format("  {} timed steps in {:.3f} s (fastest of {}), dt = {:.4g} s\n", r.m.steps,
                   r.m.wall_seconds, r.repeat, r.dt);
  s += fmt::format("  cpu/wall            {:.2f} (load average {:.2f} at the start)\n",
                   r.m.cpu_per_wall(), r.load);
  s += fmt::format("  particle-steps/s    {:.4g}  ({:.1f} ns per particle-step)\n",
                   r.particle_steps_per_second(), r.ns_per_particle_step());
  s += fmt::format("  time per step       {:.4g} ms\n", 1e3 * r.seconds_per_step());
  s += fmt::format("  contacts            {} sphere-sphere ({} slots) + {} wall, "
                   "{:.2f} per particle\n",
                   r.pair_contacts, r.pair_slots, r.wall_contacts,
                   static_cast<double>(2 * r.pair_contacts + r.wall_contacts) /
                       static_cast<double>(r.particles));
  s += fmt::format("  neighbour rebuilds  {} during the timed steps\n", r.m.rebuilds);
  if (r.m.times.fused_steps > 0)
    s += fmt::format("  fused steps         {:.0f} % (the sum and integration inside the pair "
                     "loop, timed as its contact kernel)\n",
                     100.0 * r.m.times.per_step(r.m.times.fused_steps));
  s += fmt::format("  OpenMP              {:.2f} parallel regions and {:.2f} barriers per step "
                   "(none on one thread); {:.2f} % of the step in single-thread sections\n",
                   r.m.times.parallel_regions_per_step(), r.m.times.barriers_per_step(),
                   100.0 * r.m.times.serial_fraction());
  s += fmt::format("  peak RSS            {:.1f} MiB, {:.0f} bytes per particle above the "
                   "{:.1f} MiB baseline\n",
                   static_cast<double>(r.peak_rss) / 1048576.0, r.bytes_per_particle(),
                   static_cast<double>(r.baseline_rss) / 1048576.0);
  s += fmt::format("\n  {:<26} {:>10} {:>10}\n", "stage", "seconds", "% of step");
  for (const Stage& st : r.stages())
    s += fmt::format("  {:<26} {:>10.4f} {:>10.1f}\n", st.label, st.seconds,
                     100.0 * st.seconds / r.m.wall_seconds);
  s += fmt::format("  {:<26} {:>10.4f} {:>10.1f}\n", "total", r.m.wall_seconds, 100.0);
  return s;
}

Json to_json(const BenchResult& r) {
  Json stages = Json::object();
  for (const Stage& st : r.stages()) stages[st.key] = st.seconds;
  Json j;
  j["workload"] = r.workload;
  j["description"] = r.description;
  j["particles"] = r.particles;
  if (r.lattice_side > 0) {
    j["lattice_side"] = r.lattice_side;
    j["shuffled"] = r.shuffled;
    j["reorder_every"] = r.reorder_every;
  }
  if (!r.point_a_source.empty()) {
    j["point_a_source"] = r.point_a_source;
    j["point_a_file"] = r.point_a_file;
    j["config_hash"] = r.config_hash;
  }
  j["steps"] = r.m.steps;
  j["repeat"] = r.repeat;
  j["wall_seconds"] = r.m.wall_seconds;
  j["particle_steps_per_second"] = r.particle_steps_per_second();
  j["ns_per_particle_step"] = r.ns_per_particle_step();
  j["seconds_per_step"] = r.seconds_per_step();
  j["threads"] = r.threads;
  j["peak_rss_bytes"] = r.peak_rss;
  j["baseline_rss_bytes"] = r.baseline_rss;
  j["bytes_per_particle"] = r.bytes_per_particle();
  j["simd"] = simd_isa();
  j["cpu_seconds"] = r.m.cpu_seconds;
  j["cpu_per_wall"] = r.m.cpu_per_wall();
  j["load_average"] = r.load;
  j["stages"] = stages;
  j["contacts"] = r.pair_contacts;
  j["wall_contacts"] = r.wall_contacts;
  j["contact_slots"] = r.pair_slots;
  j["neighbor_rebuilds"] = r.m.rebuilds;
  j["parallel_regions_per_step"] = r.m.times.parallel_regions_per_step();
  j["barriers_per_step"] = r.m.times.barriers_per_step();
  j["fused_fraction"] = r.m.times.per_step(r.m.times.fused_steps);
  j["serial_fraction"] = r.m.times.serial_fraction();
  j["dt"] = r.dt;
  j["build_type"] = VIBROTRIAX_BUILD_TYPE;
  j["compiler"] = __VERSION__;
  j["code_version"] = VIBROTRIAX_VERSION;
  return j;
}

}  // namespace vt::cli
