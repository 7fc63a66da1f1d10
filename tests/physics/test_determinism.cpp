// Results do not depend on the thread count: forces are gathered per
// particle in a fixed order, so 1 to 4 threads give the same bits, rebuilds
// of the neighbour list (work-shared too) included.
#include <gtest/gtest.h>

#include <cstring>
#include <utility>
#include <omp.h>

#include "bits.hpp"
#include "config/config.hpp"
#include "engine/force_sum.hpp"
#include "protocol/protocol.hpp"
#include "run/experiment.hpp"
#include "setup/specimen.hpp"

namespace {

using vt_test::same_bits;

struct ThreadCount {
  explicit ThreadCount(int n) : saved(omp_get_max_threads()) { omp_set_num_threads(n); }
  ~ThreadCount() { omp_set_num_threads(saved); }
  int saved;
};

// From a dense, sheared state with thousands of contacts (the beginning of
// compaction is a dilute gas and would prove little), 2000 steps of
// `config` with each thread count give the same bits.
void expect_thread_independent(const vt::Config& config) {
  vt::Simulation start = vt::build_simulation(config);
  vt::Protocol protocol(config, start);
  while (protocol.state.stage == vt::Stage::Compaction) protocol.advance();
  for (int s = 0; s < 500; ++s) protocol.advance();
  const vt::ProtocolState saved = protocol.state;

  // `threads` for every step, or (0) a count that changes from step to step,
  // as the thread tuner may change it (run/thread_tuner.hpp); the sums and
  // the integration in their own pass, or fused behind the pair loop
  // (fused_step.hpp), which this specimen's size alone would not choose.
  auto run = [&](int threads, vt::StepFusion fusion = vt::StepFusion::never) {
    ThreadCount scope(threads > 0 ? threads : 1);
    vt::Simulation sim = start;
    sim.fusion = fusion;
    vt::Protocol p(config, sim, saved);
    for (int s = 0; s < 2000; ++s) {
      if (threads == 0) omp_set_num_threads(1 + (s * 7 / 3) % 4);
      p.advance();
    }
    return sim;
  };
  const vt::Simulation one = run(1);
  std::size_t touching = 0;
  for (double u : one.pairs.overlap) touching += u > 0.0;
  EXPECT_GT(touching, 2500u);
  EXPECT_GE(one.neighbors.builds() - start.neighbors.builds(), 1);
  for (auto [threads, fusion] :
       {std::pair{2, vt::StepFusion::never}, {3, vt::StepFusion::never}, {4, vt::StepFusion::never},
        {0, vt::StepFusion::never}, {1, vt::StepFusion::always}, {2, vt::StepFusion::always},
        {3, vt::StepFusion::always}, {4, vt::StepFusion::always}, {0, vt::StepFusion::always}}) {
    SCOPED_TRACE(fusion == vt::StepFusion::always ? "fused" : "two passes");
    const vt::Simulation other = run(threads, fusion);
    const auto& p = one.particles;
    const auto& q = other.particles;
    EXPECT_TRUE(same_bits(p.x, q.x) && same_bits(p.y, q.y) && same_bits(p.z, q.z))
        << threads << " threads";
    EXPECT_TRUE(same_bits(p.vx, q.vx) && same_bits(p.vy, q.vy) && same_bits(p.vz, q.vz))
        << threads << " threads";
    EXPECT_TRUE(same_bits(p.wx, q.wx) && same_bits(p.wy, q.wy) && same_bits(p.wz, q.wz))
        << threads << " threads";
    EXPECT_TRUE(same_bits(one.pairs.ftx, other.pairs.ftx)) << threads << " threads";
    // The law's own state (empty arrays for the linear law).
    EXPECT_TRUE(same_bits(one.pairs.tdx, other.pairs.tdx)) << threads << " threads";
    EXPECT_TRUE(same_bits(one.pairs.mry, other.pairs.mry)) << threads << " threads";
    EXPECT_TRUE(same_bits(one.wall_contacts.rdz, other.wall_contacts.rdz)) << threads << " threads";
    EXPECT_TRUE(same_bits(one.pairs.noz, other.pairs.noz)) << threads << " threads";
    EXPECT_EQ(one.energy.dissipated_rolling, other.energy.dissipated_rolling);
    EXPECT_EQ(one.energy.dissipated_viscous, other.energy.dissipated_viscous);
    EXPECT_EQ(one.energy.dissipated_friction, other.energy.dissipated_friction);
    EXPECT_EQ(one.energy.dissipated_damping, other.energy.dissipated_damping);
    EXPECT_EQ(one.energy.work_boundary, other.energy.work_boundary);
    const vt::ParticleForces f = vt::sum_forces(p, one.pairs, one.wall_contacts),
                             g = vt::sum_forces(q, other.pairs, other.wall_contacts);
    EXPECT_TRUE(same_bits(f.fx, g.fx) && same_bits(f.tz, g.tz)) << threads << " threads";
    EXPECT_EQ(one.neighbors.builds(), other.neighbors.builds()) << threads << " threads";
    for (int w = 0; w < 6; ++w)
      EXPECT_EQ(one.cell.walls[w].position, other.cell.walls[w].position);
  }
}

}  // namespace

TEST(Determinism, BitwiseEqualStateWithOneToFourThreadsAndAChangingCount) {
  expect_thread_independent(vt::Config{});
}

// Hertz-Mindlin with rolling resistance and its dashpot: every array of
// their state is work-shared the same way.
TEST(Determinism, HertzMindlinWithRollingResistanceToo) {
  vt::Config config;
  config.particles.contact_law = vt::ContactLaw::hertz_mindlin;
  config.particles.restitution = 0.37;
  config.particles.rolling_friction = 0.1;
  config.particles.rolling_damping = 0.3;
  expect_thread_independent(config);
}

// Yade's shear geometry, whose slots keep last step's normal, and Yade's
// stiffness interval.
TEST(Determinism, YadeShearGeometryToo) {
  vt::Config config;
  config.particles.dashpot = vt::Dashpot::yade;
  config.particles.shear_geometry = vt::ShearGeometry::yade;
  config.servo.stiffness_interval = 10;
  expect_thread_independent(config);
}
