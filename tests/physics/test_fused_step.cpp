// The pair loop with the sum and the integration fused behind it
// (fused_step.hpp) against the two passes, one kernel call at a time: the
// blocks it finishes in the loop and those it leaves, and the same bits.
// (Whole runs on 1 to 4 threads, fused and not: test_determinism.cpp.)
#include "engine/fused_step.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <cstdint>
#include <vector>
#include <omp.h>

#include "bits.hpp"
#include "config/config.hpp"
#include "engine/simulation.hpp"
#include "setup/lattice_pack.hpp"

namespace {

using vt_test::same_bits;

// One step's kernels on `sim`, the forces of walls and pairs and the
// integration, in two passes or fused; returns the blocks the fused loop
// finished (or -1 for two passes).
int kernels(vt::Simulation& sim, bool fused, int threads) {
  vt::StepDissipation d;
  d.fit(sim.particles.size(), sim.pairs.size(), sim.wall_contacts.size());
  const vt::CellBounds box = vt::CellBounds::of(sim.cell, sim.dt);
  std::vector<std::uint8_t> integrated(vt::StepDissipation::blocks(sim.particles.size()), 0);
#pragma omp parallel num_threads(threads)
  {
    vt::compute_wall_forces(sim.wall_contacts, sim.particles, sim.cell, sim.wall_friction, sim.dt,
                            d);
#pragma omp barrier
    if (fused)
      vt::fused_pair_forces_and_integration(sim.particles, sim.pairs, sim.wall_contacts, box,
                                            sim.friction, sim.dt, sim.local_damping, d,
                                            vt::PairLoads::by_size, integrated.data());
    else
      vt::compute_pair_forces(sim.pairs, sim.particles, sim.friction, sim.dt, d);
#pragma omp barrier
    vt::sum_and_integrate(sim.particles, sim.pairs, sim.wall_contacts, box, sim.dt,
                          sim.local_damping, d.damping.data(), nullptr,
                          fused ? integrated.data() : nullptr);
  }
  vt::EnergyLedger ledger;
  d.add_to(ledger);
  sim.energy = ledger;
  int done = 0;
  for (std::uint8_t flag : integrated) done += flag;
  return fused ? done : -1;
}

void expect_same_state(const vt::Simulation& a, const vt::Simulation& b) {
  const auto &p = a.particles, &q = b.particles;
  EXPECT_TRUE(same_bits(p.x, q.x) && same_bits(p.y, q.y) && same_bits(p.z, q.z));
  EXPECT_TRUE(same_bits(p.vx, q.vx) && same_bits(p.vy, q.vy) && same_bits(p.vz, q.vz));
  EXPECT_TRUE(same_bits(p.wx, q.wx) && same_bits(p.wy, q.wy) && same_bits(p.wz, q.wz));
  EXPECT_TRUE(same_bits(a.pairs.fx, b.pairs.fx) && same_bits(a.pairs.ftz, b.pairs.ftz));
  EXPECT_EQ(a.energy.dissipated_viscous, b.energy.dissipated_viscous);
  EXPECT_EQ(a.energy.dissipated_damping, b.energy.dissipated_damping);
}

// An 18^3 lattice (23 blocks of 256 spheres, more than the loop runs ahead
// before it finishes them), its spheres given velocities and spins of their
// own, so that every slot's force and every sphere's integration differ.
vt::Simulation moving_lattice() {
  vt::Config c;
  vt::Simulation sim = vt::lattice_pack(18, c);
  sim.local_damping = 0.2;
  for (std::size_t i = 0; i < sim.particles.size(); ++i) {
    const double s = 1e-3 * static_cast<double>((i * 7919) % 101) / 101.0;
    sim.particles.set_velocity(i, vt::Vec3(s, -0.5 * s, 0.25 * s));
    sim.particles.wx[i] = 3.0 * s;
    sim.particles.wz[i] = -s;
  }
  sim.advance_one_step();  // the neighbour list and the slots' indices
  return sim;
}

// The particle blocks with slots of their own as "a": all but the last
// spheres', whose partners all come before them.
int blocks_with_slots(const vt::Simulation& sim) {
  const std::size_t n = sim.particles.size(), size = vt::ForceBlock::capacity;
  int count = 0;
  for (std::size_t first = 0; first < n; first += size)
    count += sim.pairs.a_begin[std::min(n, first + size)] > sim.pairs.a_begin[first];
  return count;
}

// The neighbour build's b_reach against every slot: per block of 256
// particles, the first slot whose "b" is one of them.
TEST(FusedStep, EachBlocksEarliestSlotAsBIsTheFirstOfAllSlots) {
  const vt::Simulation sim = moving_lattice();
  const std::size_t n = sim.particles.size();
  std::vector<vt::Index> earliest(vt::StepDissipation::blocks(n),
                                  static_cast<vt::Index>(sim.pairs.size()));
  for (std::size_t c = sim.pairs.size(); c-- > 0;)
    earliest[vt::as_size(sim.pairs.b[c]) / vt::kReachBlock] = static_cast<vt::Index>(c);
  EXPECT_EQ(std::vector<vt::Index>(sim.pairs.b_reach.begin(), sim.pairs.b_reach.end()), earliest);
  EXPECT_GT(earliest.back(), 0);
}

TEST(FusedStep, OneThreadFinishesEveryBlockWithSlotsInTheLoopWithTheTwoPassesBits) {
  const vt::Simulation start = moving_lattice();
  const auto blocks = static_cast<int>(vt::StepDissipation::blocks(start.particles.size()));
  ASSERT_GE(blocks, 20);
  EXPECT_GE(blocks_with_slots(start), blocks - 1);
  vt::Simulation two = start, fused = start;
  EXPECT_EQ(kernels(two, false, 1), -1);
  EXPECT_EQ(kernels(fused, true, 1), blocks_with_slots(start));
  expect_same_state(two, fused);
}

TEST(FusedStep, ThreadsLeaveTheBlocksWhoseSlotsCrossTheirShareForTheSecondPass) {
  const vt::Simulation start = moving_lattice();
  vt::Simulation two = start;
  kernels(two, false, 1);
  for (int threads : {2, 3, 4}) {
    SCOPED_TRACE(threads);
    vt::Simulation fused = start;
    const int done = kernels(fused, true, threads);
    // Each share but the first begins with blocks whose spheres have
    // partners in the share before (a layer of the lattice, 324 spheres),
    // and a block whose slots run on into the next share is left too.
    EXPECT_GT(done, 0);
    EXPECT_LT(done, blocks_with_slots(start));
    expect_same_state(two, fused);
  }
}

TEST(FusedStep, ASmallSpecimenFusesOnlyWhenAskedWithOneBarrierMore) {
  vt::Simulation sim = moving_lattice();
  vt::Simulation fused = sim;
  fused.fusion = vt::StepFusion::always;
  sim.fusion = vt::StepFusion::by_size;  // 18^3 spheres are far below kFusedSlots
  const int saved = omp_get_max_threads();
  omp_set_num_threads(2);  // a team, whose barriers are counted
  const auto before = sim.times.barriers;
  sim.advance_one_step();
  fused.advance_one_step();
  omp_set_num_threads(saved);
  EXPECT_EQ(fused.times.fused_steps, 1);
  EXPECT_EQ(sim.times.fused_steps, 0);
  EXPECT_EQ(fused.times.barriers - before, sim.times.barriers - before + 1);
  expect_same_state(sim, fused);
}

// At kFusedSlots pair slots the step fuses by itself, from its second step
// (the first builds the neighbour list the fused loop reads); a periodic
// cell never does, even asked to.
TEST(FusedStep, BySizeFromKFusedSlotsOnAndNeverInAPeriodicCell) {
  vt::Simulation large = vt::lattice_pack(52, vt::Config{});  // 3 x 52^2 x 51 slots
  large.advance_one_step();
  ASSERT_GE(large.pairs.size(), vt::kFusedSlots);
  large.advance_one_step();
  EXPECT_EQ(large.times.fused_steps, 1);

  vt::Config periodic;
  periodic.cell.boundary = vt::Boundary::periodic;
  vt::Simulation cell = vt::lattice_pack(18, periodic);
  ASSERT_TRUE(cell.cell.periodic);
  cell.fusion = vt::StepFusion::always;
  cell.advance_one_step();
  cell.advance_one_step();
  EXPECT_EQ(cell.times.fused_steps, 0);
}

}  // namespace
