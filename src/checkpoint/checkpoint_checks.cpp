#include "checkpoint/detail/checkpoint_checks.hpp"

#include <utility>
#include <vector>

#include <fmt/format.h>

#include "config/test_program.hpp"
#include "io/checksum.hpp"
#include "setup/specimen.hpp"
#include "setup/specimen_checks.hpp"

namespace vt {

void corrupt(const std::string& path, const std::string& why) {
  throw CheckpointError(fmt::format("{}: corrupt checkpoint: {}", path, why));
}

namespace {

void check_stage_and_walls(const Checkpoint& c, const std::string& path) {
  const auto stage = static_cast<std::int32_t>(c.protocol.stage);
  if (stage < 1 || stage > 4) corrupt(path, "unknown stage");
  const std::vector<PlannedStage> program = plan_program(c.config);
  const std::int64_t index = c.protocol.stage_index;
  if (index < 0 || index >= static_cast<std::int64_t>(program.size()) ||
      stage_of(program[static_cast<std::size_t>(index)].kind) != c.protocol.stage)
    corrupt(path, fmt::format("its stage {} ({}) is not in its config's test program there",
                              index + 1, stage_name(c.protocol.stage)));
  for (const Wall& w : c.sim.cell.walls)
    if (static_cast<int>(w.mode) > 2) corrupt(path, "unknown wall mode");
}

void check_particles(const Checkpoint& c, const SphereMasses& masses, const std::string& path) {
  const Particles& p = c.sim.particles;
  const std::size_t n = p.size();
  for (const auto* a : {&p.y, &p.z, &p.vx, &p.vy, &p.vz, &p.wx, &p.wy, &p.wz, &p.radius,
                        &masses.mass, &masses.inertia})
    if (a->size() != n) corrupt(path, "particle arrays differ in length");
  if (p.id.size() != n) corrupt(path, "particle arrays differ in length");
  for (std::size_t i = 0; i < n; ++i)
    if (masses.mass[i] != p.mass(i) || masses.inertia[i] != p.inertia(i))
      corrupt(path, fmt::format("particle {} has a mass or moment of inertia that its radius "
                                "and the config's particles.density do not give",
                                p.id[i]));
  if (static_cast<std::int64_t>(n) != c.config.particles.count &&
      c.config.particles.initial_file.empty())
    corrupt(path, fmt::format("{} particles, the stored config says {}", n,
                              c.config.particles.count));
}

// Before the first step the neighbour list has never been built: no slots,
// no index arrays, no reference positions; the first step builds them all.
// That state (a checkpoint at step 0) is consistent too.
bool never_built(const Checkpoint& c) {
  const auto& last = c.sim.neighbors.last_build();
  return last.builds == 0 && last.x.empty() && last.y.empty() && last.z.empty() &&
         c.sim.pairs.a.empty() && c.sim.pairs.a_begin.empty() && c.sim.pairs.b_begin.empty() &&
         c.sim.wall_contacts.particle.empty() && c.sim.wall_contacts.particle_begin.empty();
}

void check_pairs(const PairContacts& pc, std::size_t n, bool built, const std::string& path) {
  const std::size_t m = pc.size();
  for (const auto* a : {&pc.kn, &pc.cn, &pc.ftx, &pc.fty, &pc.ftz, &pc.overlap,
                        &pc.fx, &pc.fy, &pc.fz, &pc.mx, &pc.my, &pc.mz})
    if (a->size() != m) corrupt(path, "pair arrays differ in length");
  if (pc.b.size() != m || pc.b_slot.size() != m)
    corrupt(path, "pair index arrays have the wrong length");
  if (!pc.dashpot.empty() && pc.dashpot.size() != m)  // empty: format 2
    corrupt(path, "pair arrays differ in length");
  if (built && (pc.a_begin.size() != n + 1 || pc.b_begin.size() != n + 1))
    corrupt(path, "pair index arrays have the wrong length");
  for (std::size_t s = 0; s < m; ++s)
    if (pc.a[s] < 0 || pc.a[s] >= pc.b[s] || static_cast<std::size_t>(pc.b[s]) >= n ||
        pc.b_slot[s] < 0 || static_cast<std::size_t>(pc.b_slot[s]) >= m)
      corrupt(path, "a pair refers to a particle that does not exist");
  for (const auto* offsets : {&pc.a_begin, &pc.b_begin})
    for (std::size_t i = 0; i < n && built; ++i)
      if ((*offsets)[i] > (*offsets)[i + 1] || (*offsets)[0] != 0 ||
          static_cast<std::size_t>((*offsets)[n]) != m)
        corrupt(path, "the pair index is not ordered");
  // The slots sorted by (a, b), as the CSR says, and b_slot listing each
  // slot once, under its "b": the force sum credits particle i with exactly
  // the slots these name (a wrong entry would move forces between spheres
  // without a trace), and the pair loop reads the "a" ends of consecutive
  // slots as neighbours (sorted_gather.hpp).
  if (!built) return;
  std::vector<bool> listed(m, false);
  for (std::size_t i = 0; i < n; ++i) {
    for (auto s = as_size(pc.a_begin[i]); s < as_size(pc.a_begin[i + 1]); ++s)
      if (as_size(pc.a[s]) != i || (s > as_size(pc.a_begin[i]) && pc.b[s - 1] >= pc.b[s]))
        corrupt(path, fmt::format("pair slot {} is not where the pair index puts it", s));
    for (auto t = as_size(pc.b_begin[i]); t < as_size(pc.b_begin[i + 1]); ++t) {
      const auto s = as_size(pc.b_slot[t]);
      if (as_size(pc.b[s]) != i || listed[s])
        corrupt(path, fmt::format("pair slot {} is listed under a sphere it does not touch, "
                                  "or twice", s));
      listed[s] = true;
    }
  }
}

void check_walls(const WallContacts& wc, std::size_t n, bool built, const std::string& path) {
  const std::size_t k = wc.size();
  for (const auto* a : {&wc.kn, &wc.cn, &wc.ftx, &wc.fty, &wc.ftz, &wc.overlap,
                        &wc.normal_force, &wc.fx, &wc.fy, &wc.fz, &wc.mx, &wc.my, &wc.mz})
    if (a->size() != k) corrupt(path, "wall contact arrays differ in length");
  if (!wc.dashpot.empty() && wc.dashpot.size() != k)  // empty: format 2
    corrupt(path, "wall contact arrays differ in length");
  if (wc.wall.size() != k ||
      (built && (wc.particle_begin.size() != n + 1 || wc.particle_begin[0] != 0 ||
                 static_cast<std::size_t>(wc.particle_begin[n]) != k)))
    corrupt(path, "wall contact index arrays have the wrong length");
  for (std::size_t i = 0; i < n && built; ++i)
    if (wc.particle_begin[i] > wc.particle_begin[i + 1])
      corrupt(path, "the wall contact index is not ordered");
  for (std::size_t s = 0; s < k; ++s)
    if (wc.particle[s] < 0 || static_cast<std::size_t>(wc.particle[s]) >= n || wc.wall[s] < 0 ||
        wc.wall[s] > 5)
      corrupt(path, "a wall contact refers to a particle or wall that does not exist");
  // Sorted by particle, as the CSR says (the force sum reads them by it).
  for (std::size_t i = 0; i < n && built; ++i)
    for (auto s = as_size(wc.particle_begin[i]); s < as_size(wc.particle_begin[i + 1]); ++s)
      if (as_size(wc.particle[s]) != i)
        corrupt(path, fmt::format("wall contact {} is not where the wall contact index puts it", s));
}

}  // namespace

void check_consistency(const Checkpoint& c, const SphereMasses& masses, const std::string& path) {
  check_particles(c, masses, path);
  const std::size_t n = c.sim.particles.size();
  const bool built = !never_built(c);
  check_pairs(c.sim.pairs, n, built, path);
  check_walls(c.sim.wall_contacts, n, built, path);
  const auto& last = c.sim.neighbors.last_build();
  if (built && (last.x.size() != n || last.y.size() != n || last.z.size() != n))
    corrupt(path, "neighbour reference positions have the wrong length");
  check_stage_and_walls(c, path);
}

void share_alike_constants(Checkpoint& c, const std::string& path) {
  const auto share = [&](auto& contacts, const std::optional<AlikeConstants>& alike,
                         const char* what) {
    if (!alike) return;
    for (std::size_t s = 0; s < contacts.size(); ++s)
      if (contacts.kn[s] != alike->kn || contacts.cn[s] != alike->cn)
        corrupt(path, fmt::format("{} slot {} has other contact constants than its spheres give",
                                   what, s));
    contacts.alike = alike;
    contacts.resize(contacts.size());  // frees the per-slot copies
  };
  share(c.sim.pairs, alike_pair_constants(c.sim.particles, c.sim.material), "pair");
  share(c.sim.wall_contacts, alike_wall_constants(c.sim.particles, c.sim.material), "wall");
}

// The law's parts that the config holds (material_of), and the slots' law
// from them; the stored ratios k_t / k_n stay the file's. The state a law
// carries must be there, for every slot, exactly when the config has it.
void set_law_from_config(Checkpoint& c, const std::string& path) {
  const Material m = material_of(c.config);
  Material& own = c.sim.material;
  own.yade_dashpot = m.yade_dashpot;
  own.yade_shear = m.yade_shear;
  own.hertz_mindlin = m.hertz_mindlin;
  own.poisson = m.poisson;
  own.wall_poisson = m.wall_poisson;
  own.mindlin_rescale = m.mindlin_rescale;
  own.rolling_friction = m.rolling_friction;
  own.rolling_damping = m.rolling_damping;
  const auto set = [&](auto& contacts, const SlotRatios& ratios, const char* what) {
    const double stored_ratio = contacts.law.tangential_ratio;
    contacts.law = slot_law(own, ratios);
    contacts.law.tangential_ratio = stored_ratio;
    const std::size_t n = contacts.size();
    const auto sized = [&](std::initializer_list<const AlignedVector<double>*> arrays, bool kept) {
      for (const auto* a : arrays)
        if (a->size() != (kept ? n : 0))
          corrupt(path, fmt::format("the {} slots' law state does not match its config's law", what));
    };
    sized({&contacts.tdx, &contacts.tdy, &contacts.tdz}, own.hertz_mindlin);
    if constexpr (requires { contacts.nox; })
      sized({&contacts.nox, &contacts.noy, &contacts.noz}, own.yade_shear);
    sized({&contacts.mrx, &contacts.mry, &contacts.mrz, &contacts.rdx, &contacts.rdy, &contacts.rdz},
          contacts.law.rolling());
  };
  set(c.sim.pairs, pair_ratios(own), "pair");
  set(c.sim.wall_contacts, wall_ratios(own), "wall");
  // The boundary too: a periodic cell's slots have their image shifts and
  // touch no face.
  const bool periodic = c.config.cell.boundary == Boundary::periodic;
  c.sim.cell.periodic = c.sim.pairs.periodic = periodic;
  c.sim.max_strain_rate = c.config.servo.max_strain_rate;
  for (const auto* shift : {&c.sim.pairs.sx, &c.sim.pairs.sy, &c.sim.pairs.sz})
    if (shift->size() != (periodic ? c.sim.pairs.size() : 0))
      corrupt(path, "the pair slots' image shifts do not match its config's cell.boundary");
  if (periodic && c.sim.wall_contacts.size() != 0)
    corrupt(path, "a periodic cell's spheres touch walls");
}

Checkpoint checked_checkpoint(CheckpointParts& parts, const std::string& path) {
  Checkpoint c = std::move(parts.checkpoint);
  try {
    c.config = parse_saved_config(parts.labels.config, path + ":config");
  } catch (const ConfigError& e) {
    corrupt(path, fmt::format("its config is invalid: {}", e.what()));
  }
  // The hash of the text as stored: a config written by an older version
  // lacks keys added since, which to_toml would now write.
  Checksum stored;
  stored.add(parts.labels.config.data(), parts.labels.config.size());
  if (stored.hex() != parts.labels.config_hash) corrupt(path, "the config does not match its hash");
  NeighborState& n = parts.neighbors;
  c.sim.neighbors.restore(n.skin, n.reorder_every, std::move(n.last),
                          largest_radius(c.sim.particles));
  // Set by the config, and not stored (a state of a version before them
  // has none): Yade's servo limit, stiffness interval, strain rule and
  // dashpot, the contact law beyond the linear one's constants, rolling
  // resistance.
  c.sim.particles.density = c.config.particles.density;
  c.sim.servo.limit_before_filter = c.config.servo.limit == ServoLimit::before_filter;
  c.sim.servo.stiffness_interval = c.config.servo.stiffness_interval;
  c.sim.servo.yade_strain_rule = c.config.servo.strain_rule == StrainRule::yade;
  set_law_from_config(c, path);
  check_consistency(c, parts.masses, path);
  share_alike_constants(c, path);
  // Sized as the engine keeps them (a format-2 file has no dashpot forces:
  // they start at zero).
  c.sim.pairs.resize(c.sim.pairs.size());
  c.sim.wall_contacts.resize(c.sim.wall_contacts.size());
  return c;
}

}  // namespace vt
