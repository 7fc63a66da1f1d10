// Checkpoints in-process: a written and re-read state is the same bits, and
// a run continued from a checkpoint ends bitwise where the uninterrupted run
// ends, from compaction, shear and vibration alike.
#include <gtest/gtest.h>

#include <algorithm>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <map>

#include "bits.hpp"
#include "checkpoint/checkpoint.hpp"
#include "config/config.hpp"
#include "engine/force_sum.hpp"
#include "protocol/protocol.hpp"
#include "run/experiment.hpp"
#include "setup/specimen.hpp"

namespace fs = std::filesystem;

namespace {

vt::Config small_config() {
  return vt::load_config(std::string(VT_SOURCE_DIR) + "/configs/small.toml");
}

using vt_test::same_bits;

// Every array and scalar of the state, compared bit for bit.
void expect_same_state(const vt::Simulation& a, const vt::Simulation& b, const std::string& where) {
  const auto& p = a.particles;
  const auto& q = b.particles;
  for (auto m : {&vt::Particles::x, &vt::Particles::y, &vt::Particles::z, &vt::Particles::vx,
                 &vt::Particles::vy, &vt::Particles::vz, &vt::Particles::wx, &vt::Particles::wy,
                 &vt::Particles::wz, &vt::Particles::radius})
    EXPECT_TRUE(same_bits(p.*m, q.*m)) << where;
  EXPECT_EQ(p.density, q.density) << where;
  const vt::ParticleForces f = vt::sum_forces(p, a.pairs, a.wall_contacts),
                           g = vt::sum_forces(q, b.pairs, b.wall_contacts);
  for (auto m : {&vt::ParticleForces::fx, &vt::ParticleForces::fy, &vt::ParticleForces::fz,
                 &vt::ParticleForces::tx, &vt::ParticleForces::ty, &vt::ParticleForces::tz})
    EXPECT_TRUE(same_bits(f.*m, g.*m)) << where;
  EXPECT_TRUE(same_bits(p.id, q.id)) << where;
  const auto& c = a.pairs;
  const auto& d = b.pairs;
  EXPECT_TRUE(same_bits(c.a, d.a) && same_bits(c.b, d.b)) << where;
  for (auto m : {&vt::PairContacts::kn, &vt::PairContacts::cn,
                 &vt::PairContacts::ftx, &vt::PairContacts::fty, &vt::PairContacts::ftz,
                 &vt::PairContacts::overlap, &vt::PairContacts::fx, &vt::PairContacts::mz})
    EXPECT_TRUE(same_bits(c.*m, d.*m)) << where;
  EXPECT_EQ(c.law.tangential_ratio, d.law.tangential_ratio) << where;
  for (const auto& [mine, theirs] : {std::pair{&a.pairs.alike, &b.pairs.alike},
                                     std::pair{&a.wall_contacts.alike, &b.wall_contacts.alike}}) {
    ASSERT_EQ(mine->has_value(), theirs->has_value()) << where;
    if (!mine->has_value()) continue;
    EXPECT_EQ((*mine)->radius, (*theirs)->radius) << where;
    EXPECT_EQ((*mine)->kn, (*theirs)->kn) << where;
    EXPECT_EQ((*mine)->cn, (*theirs)->cn) << where;
  }
  EXPECT_TRUE(same_bits(a.wall_contacts.ftx, b.wall_contacts.ftx)) << where;
  EXPECT_TRUE(same_bits(a.wall_contacts.particle, b.wall_contacts.particle)) << where;
  for (int w = 0; w < 6; ++w) {
    EXPECT_EQ(a.cell.walls[w].position, b.cell.walls[w].position) << where;
    EXPECT_EQ(a.cell.walls[w].velocity, b.cell.walls[w].velocity) << where;
    EXPECT_EQ(a.cell.walls[w].translation, b.cell.walls[w].translation) << where;
    EXPECT_EQ(a.cell.walls[w].mode, b.cell.walls[w].mode) << where;
  }
  EXPECT_EQ(a.step, b.step) << where;
  EXPECT_EQ(a.friction, b.friction) << where;
  EXPECT_EQ(a.neighbors.builds(), b.neighbors.builds()) << where;
  EXPECT_TRUE(same_bits(a.neighbors.last_build().x, b.neighbors.last_build().x)) << where;
}

std::string temp_dir(const std::string& name) {
  const fs::path dir = fs::path(::testing::TempDir()) / ("vt_checkpoint_" + name);
  fs::remove_all(dir);
  fs::create_directories(dir);
  return dir.string();
}

}  // namespace

TEST(Checkpoint, RoundTripRestoresEveryBit) {
  const vt::Config config = small_config();
  vt::Simulation sim = vt::build_simulation(config);
  vt::Protocol protocol(config, sim);
  while (sim.step < 12000) protocol.advance();  // mid-shear: friction on, tangential forces set
  vt::RunRecord record;
  record.stages.push_back({"compaction", 9441, 0.15, 0.3, {}});
  record.series_rows = 42;

  const std::string path = temp_dir("roundtrip") + "/state.h5";
  vt::write_checkpoint(path, config, sim, protocol.state, record);
  EXPECT_FALSE(fs::exists(path + ".tmp"));
  const vt::Checkpoint back = vt::read_checkpoint(path);

  expect_same_state(sim, back.sim, "after reading back");
  EXPECT_EQ(back.config, config);
  EXPECT_EQ(back.protocol.stage, vt::Stage::Shear);
  EXPECT_EQ(back.protocol.stage_start_step, protocol.state.stage_start_step);
  EXPECT_EQ(back.protocol.reference_length, protocol.state.reference_length);
  EXPECT_EQ(back.protocol.lateral_sum, protocol.state.lateral_sum);
  ASSERT_EQ(back.record.stages.size(), 1u);
  EXPECT_EQ(back.record.stages[0].name, "compaction");
  EXPECT_EQ(back.record.stages[0].steps, 9441);
  EXPECT_EQ(back.record.series_rows, 42);
  double tangential = 0.0;
  for (double f : back.sim.pairs.ftx) tangential += std::abs(f);
  EXPECT_GT(tangential, 0.0) << "the saved state should carry tangential forces";

  // The sample's spheres are alike, so its slots share their constants
  // after reading too, and the file lists them per slot for its readers.
  EXPECT_TRUE(back.sim.pairs.alike.has_value());
  EXPECT_TRUE(back.sim.pairs.kn.empty());
  EXPECT_TRUE(back.sim.wall_contacts.alike.has_value());

  const vt::CheckpointInfo info = vt::inspect_checkpoint(path);
  EXPECT_EQ(info.step, 12000);
  EXPECT_EQ(info.stage, "shear");
  EXPECT_EQ(info.particles, 200);
  EXPECT_EQ(info.config_hash, vt::config_hash(config));
}

TEST(Checkpoint, ContinuingFromACheckpointIsBitExactInEveryStage) {
  const vt::Config config = small_config();
  const std::string dir = temp_dir("continue");
  // One uninterrupted run, saving on the way at a step inside each stage:
  // 3000 steps into compaction, 2000 into shear, 1000 into vibration.
  std::map<std::int64_t, vt::Stage> saves;
  vt::Simulation reference = vt::build_simulation(config);
  vt::Protocol protocol(config, reference);
  while (!protocol.finished()) {
    protocol.advance();
    const std::int64_t into_stage = reference.step - protocol.state.stage_start_step;
    const vt::Stage stage = protocol.state.stage;
    if ((stage == vt::Stage::Compaction && into_stage == 3000) ||
        (stage == vt::Stage::Shear && into_stage == 2000) ||
        (stage == vt::Stage::Vibration && into_stage == 1000)) {
      saves[reference.step] = stage;
      vt::write_checkpoint(dir + "/" + std::to_string(reference.step) + ".h5", config, reference,
                           protocol.state, {});
    }
  }
  ASSERT_EQ(saves.size(), 3u);
  for (const auto& [step, stage] : saves) {
    vt::Checkpoint c = vt::read_checkpoint(dir + "/" + std::to_string(step) + ".h5");
    vt::Protocol resumed(c.config, c.sim, c.protocol);
    while (!resumed.finished()) resumed.advance();
    expect_same_state(reference, c.sim, "resumed from step " + std::to_string(step));
    EXPECT_EQ(resumed.state.window_sum, protocol.state.window_sum);
    EXPECT_EQ(resumed.state.sigma_z_a, protocol.state.sigma_z_a);
  }
}

// A checkpoint written before the first step, when the neighbour list has
// never been built (no slots, no index arrays), reads back and continues to
// the uninterrupted run's end, bit for bit.
TEST(Checkpoint, ACheckpointAtStepZeroReadsAndContinuesBitExact) {
  const vt::Config config = small_config();
  const std::string path = temp_dir("step0") + "/step0.h5";
  vt::Simulation reference = vt::build_simulation(config);
  vt::Protocol protocol(config, reference);
  ASSERT_EQ(reference.step, 0);
  ASSERT_EQ(reference.neighbors.builds(), 0);
  vt::write_checkpoint(path, config, reference, protocol.state, {});
  vt::Checkpoint c = vt::read_checkpoint(path);
  EXPECT_EQ(c.sim.step, 0);
  EXPECT_EQ(c.sim.neighbors.builds(), 0);
  // Through the first neighbour builds (and the reordering at the first).
  constexpr int kSteps = 1000;
  for (int s = 0; s < kSteps; ++s) protocol.advance();
  vt::Protocol resumed(c.config, c.sim, c.protocol);
  for (int s = 0; s < kSteps; ++s) resumed.advance();
  ASSERT_EQ(c.sim.step, kSteps);
  EXPECT_GT(c.sim.neighbors.builds(), 1);
  expect_same_state(reference, c.sim, "resumed from step 0");
  EXPECT_EQ(resumed.state.compaction_stress_error, protocol.state.compaction_stress_error);
}

TEST(Checkpoint, RejectsDamagedFilesWithAClearError) {
  const vt::Config config = small_config();
  vt::Simulation sim = vt::build_simulation(config);
  vt::Protocol protocol(config, sim);
  for (int s = 0; s < 500; ++s) protocol.advance();
  const std::string dir = temp_dir("damaged");
  const std::string good = dir + "/good.h5";
  vt::write_checkpoint(good, config, sim, protocol.state, {});
  const auto size = fs::file_size(good);
  std::string bytes(size, '\0');
  std::ifstream(good, std::ios::binary).read(bytes.data(), static_cast<std::streamsize>(size));

  auto expect_rejected = [&](const std::string& name, const std::string& content) {
    const std::string path = dir + "/" + name;
    std::ofstream(path, std::ios::binary) << content;
    try {
      vt::read_checkpoint(path);
      ADD_FAILURE() << name << " was accepted";
    } catch (const vt::CheckpointError& e) {
      EXPECT_NE(std::string(e.what()).find(path), std::string::npos) << e.what();
    }
  };
  expect_rejected("truncated.h5", bytes.substr(0, size / 2));
  expect_rejected("empty.h5", "");
  expect_rejected("text.h5", "this is not a checkpoint\n");
  // Flip one bit at many places through the file, data and HDF5 metadata
  // alike: the whole-file checksum catches each one before HDF5 parses it.
  int rejected = 0, tried = 0;
  for (std::size_t at = size / 10; at < size; at += size / 10, ++tried) {
    std::string flipped = bytes;
    flipped[at] = static_cast<char>(flipped[at] ^ 0x10);
    const std::string path = dir + "/flipped.h5";
    std::ofstream(path, std::ios::binary) << flipped;
    try {
      vt::read_checkpoint(path);
    } catch (const vt::CheckpointError&) {
      ++rejected;
    }
  }
  EXPECT_EQ(rejected, tried);
  EXPECT_GE(tried, 9);
}

// Negating two velocities flips bit 63 of two 8-byte words: the format-1
// checksum, (state ^ word) * prime, let exactly such pairs cancel.
TEST(Checkpoint, RejectsTwoFlippedSignBits) {
  const vt::Config config = small_config();
  vt::Simulation sim = vt::build_simulation(config);
  vt::Protocol protocol(config, sim);
  for (int s = 0; s < 500; ++s) protocol.advance();
  const std::string dir = temp_dir("signs");
  const std::string path = dir + "/signs.h5";
  vt::write_checkpoint(path, config, sim, protocol.state, {});
  const auto size = fs::file_size(path);
  std::string bytes(size, '\0');
  std::ifstream(path, std::ios::binary).read(bytes.data(), static_cast<std::streamsize>(size));

  // particles/vx[0] and [1] as stored (little-endian doubles, contiguous).
  std::string first_two(16, '\0');
  std::memcpy(first_two.data(), sim.particles.vx.data(), 16);
  const std::size_t at = bytes.find(first_two);
  ASSERT_NE(at, std::string::npos) << "vx[0..1] not found in the file";
  ASSERT_EQ(bytes.find(first_two, at + 1), std::string::npos) << "vx[0..1] is not unique";
  bytes[at + 7] = static_cast<char>(bytes[at + 7] ^ 0x80);
  bytes[at + 15] = static_cast<char>(bytes[at + 15] ^ 0x80);
  double negated[2];
  std::memcpy(negated, bytes.data() + at, 16);
  ASSERT_EQ(negated[0], -sim.particles.vx[0]);
  ASSERT_EQ(negated[1], -sim.particles.vx[1]);
  std::ofstream(path, std::ios::binary | std::ios::trunc) << bytes;
  try {
    vt::read_checkpoint(path);
    ADD_FAILURE() << "a checkpoint with two negated velocities was accepted";
  } catch (const vt::CheckpointError& e) {
    EXPECT_NE(std::string(e.what()).find(path), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("checksum mismatch"), std::string::npos) << e.what();
  }
}

// Masses and contact constants are derived from the radii, the density and
// the material, not stored in memory; the file still holds them, and a file
// whose copies disagree with what the config gives is refused, naming what.
TEST(Checkpoint, RejectsMassesAndConstantsThatTheConfigDoesNotGive) {
  const vt::Config config = small_config();
  vt::Simulation sim = vt::build_simulation(config);
  vt::Protocol protocol(config, sim);
  for (int s = 0; s < 500; ++s) protocol.advance();
  ASSERT_TRUE(sim.pairs.alike.has_value());
  ASSERT_GT(sim.pairs.size(), 3u);
  const std::string dir = temp_dir("derived");
  auto expect_rejected = [&](const vt::Simulation& state, const std::string& name,
                             const std::string& says) {
    const std::string path = dir + "/" + name;
    vt::write_checkpoint(path, config, state, protocol.state, {});
    try {
      vt::read_checkpoint(path);
      ADD_FAILURE() << name << " was accepted";
    } catch (const vt::CheckpointError& e) {
      EXPECT_NE(std::string(e.what()).find(path), std::string::npos) << e.what();
      EXPECT_NE(std::string(e.what()).find(says), std::string::npos) << e.what();
    }
  };
  // Masses from another density than the config's.
  vt::Simulation denser = sim;
  denser.particles.density = 1.001 * config.particles.density;
  expect_rejected(denser, "density.h5",
                  "particle " + std::to_string(sim.particles.id[0]) +
                      " has a mass or moment of inertia");
  // One slot with its own k_n among alike spheres.
  vt::Simulation stiffer = sim;
  stiffer.pairs.alike.reset();
  stiffer.pairs.resize(sim.pairs.size());
  std::fill(stiffer.pairs.kn.begin(), stiffer.pairs.kn.end(), sim.pairs.alike->kn);
  std::fill(stiffer.pairs.cn.begin(), stiffer.pairs.cn.end(), sim.pairs.alike->cn);
  stiffer.pairs.kn[3] *= 2.0;
  expect_rejected(stiffer, "stiffer.h5", "pair slot 3 has other contact constants");
  // The same per-slot copies with the shared values are accepted, and shared again.
  stiffer.pairs.kn[3] = sim.pairs.alike->kn;
  const std::string path = dir + "/per-slot.h5";
  vt::write_checkpoint(path, config, stiffer, protocol.state, {});
  const vt::Checkpoint back = vt::read_checkpoint(path);
  EXPECT_TRUE(back.sim.pairs.alike.has_value());
  EXPECT_TRUE(back.sim.pairs.kn.empty());
  EXPECT_EQ(back.sim.pairs.alike->kn, sim.pairs.alike->kn);
}
