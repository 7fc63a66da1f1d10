// Microbenchmarks of the step's kernels on the lattice pack (every sphere in
// contact with its six neighbours), one size per argument: the pair force law
// (contacts/s), the per-particle sum and the neighbour build (particles/s).
// Threads: OMP_NUM_THREADS, as for the CLI.
#include <cstdint>

#include <benchmark/benchmark.h>

#include "engine/contact_kernel.hpp"
#include "engine/force_sum.hpp"
#include "engine/simulation.hpp"
#include "setup/lattice_pack.hpp"

namespace {

// The lattice of about `particles` spheres with its contact lists built and
// one step's contact forces in them, as in the middle of a run.
vt::Simulation prepared_lattice(std::int64_t particles) {
  vt::Simulation sim = vt::lattice_pack(vt::lattice_side_for(particles));
  // Twice: a rebuild fills a second set of arrays and swaps it in, and only
  // once both sets exist is a rebuild free of first-touch page faults (which
  // made a single timed rebuild up to five times slower).
  for (int build = 0; build < 2; ++build)
    sim.neighbors.rebuild(sim.particles, sim.cell, sim.material, sim.pairs, sim.wall_contacts);
  vt::compute_pair_forces(sim.pairs, sim.particles, sim.friction, sim.dt);
  vt::compute_wall_forces(sim.wall_contacts, sim.particles, sim.cell, sim.wall_friction, sim.dt);
  return sim;
}

void set_size_counters(benchmark::State& state, const vt::Simulation& sim) {
  state.counters["particles"] = static_cast<double>(sim.particles.size());
  state.counters["contacts"] = static_cast<double>(sim.pairs.size());
}

// The particles do not move between iterations, so every iteration sees the
// same contacts; the tangential forces keep growing towards the Coulomb
// limit, which costs the kernel the same as in a run (it is branch-free).
void BM_PairForces(benchmark::State& state) {
  vt::Simulation sim = prepared_lattice(state.range(0));
  vt::StepDissipation dissipation;
  dissipation.fit(sim.particles.size(), sim.pairs.size(), sim.wall_contacts.size());
  for (auto _ : state) {
    vt::compute_pair_forces(sim.pairs, sim.particles, sim.friction, sim.dt, dissipation);
    benchmark::DoNotOptimize(sim.pairs.fx.data());
    benchmark::ClobberMemory();
  }
  state.SetItemsProcessed(state.iterations() * static_cast<std::int64_t>(sim.pairs.size()));
  set_size_counters(state, sim);
}

void BM_SumForces(benchmark::State& state) {
  vt::Simulation sim = prepared_lattice(state.range(0));
  for (auto _ : state) {
    // As the step sums them: block by block.
    vt::for_each_force_block(sim.particles, sim.pairs, sim.wall_contacts, 0,
                             sim.particles.size(),
                             [](std::size_t, std::size_t, const vt::ForceBlock& f) {
                               benchmark::DoNotOptimize(f.fx);
                               benchmark::ClobberMemory();
                             });
  }
  state.SetItemsProcessed(state.iterations() *
                          static_cast<std::int64_t>(sim.particles.size()));
  set_size_counters(state, sim);
}

// Cell list, candidate search, CSR indices, contact constants and the merge
// of the persistent tangential forces: everything a rebuild does.
void BM_NeighborRebuild(benchmark::State& state) {
  vt::Simulation sim = prepared_lattice(state.range(0));
  for (auto _ : state) {
    sim.neighbors.rebuild(sim.particles, sim.cell, sim.material, sim.pairs, sim.wall_contacts);
    benchmark::DoNotOptimize(sim.pairs.a.data());
    benchmark::ClobberMemory();
  }
  state.SetItemsProcessed(state.iterations() *
                          static_cast<std::int64_t>(sim.particles.size()));
  set_size_counters(state, sim);
}

// 10^3 .. 10^6 particles (the lattice rounds them to 10^3, 22^3, 46^3, 100^3).
void lattice_sizes(benchmark::internal::Benchmark* b) {
  for (std::int64_t n : {1000, 10000, 100000, 1000000}) b->Arg(n);
  b->UseRealTime();   // OpenMP threads: CPU time would add them up
}

BENCHMARK(BM_PairForces)->Apply(lattice_sizes)->Unit(benchmark::kMicrosecond);
BENCHMARK(BM_SumForces)->Apply(lattice_sizes)->Unit(benchmark::kMicrosecond);
BENCHMARK(BM_NeighborRebuild)->Apply(lattice_sizes)->Unit(benchmark::kMillisecond);

}  // namespace

BENCHMARK_MAIN();
