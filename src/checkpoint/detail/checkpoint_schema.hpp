// The one list of what a checkpoint holds: every field of the run's state
// with its name in the file, walked by each archive that writes or reads a
// checkpoint (the HDF5 file, and the stream from the sandboxed reader), so
// that none of them can disagree with another about a field. Internal.
#pragma once

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <string>
#include <type_traits>
#include <utility>
#include <vector>

#include <fmt/format.h>

#include "checkpoint/checkpoint.hpp"
#include "engine/force_sum.hpp"

namespace vt {

// The particles' masses and moments of inertia. The particles do not store
// them (they follow from the radii and the config's density); the file keeps
// them for its readers, and reading checks them.
struct SphereMasses {
  AlignedVector<double> mass, inertia;
  static SphereMasses of(const Particles& p) {
    SphereMasses m;
    m.mass.reserve(p.size());
    m.inertia.reserve(p.size());
    for (std::size_t i = 0; i < p.size(); ++i) {
      m.mass.push_back(p.mass(i));
      m.inertia.push_back(p.inertia(i));
    }
    return m;
  }
};

// What a checkpoint says about itself, besides the state.
struct Labels {
  std::string kind, code_version, units, config, config_hash, phase;
};

template <class Archive, class L> void visit_labels(Archive& ar, L& labels) {
  // For people opening the file with h5py; the reader trusts the header.
  ar.text("format", labels.kind);
  ar.text("code_version", labels.code_version);
  ar.text("units", labels.units);
  ar.text("config", labels.config);
  ar.text("config_hash", labels.config_hash);
  ar.text("phase", labels.phase);
}

// The stage records as four fields: the names as one text, a line each, and
// three arrays. Archives call these from their stages().
template <class Archive> void write_stages(Archive& ar, const std::vector<StageRecord>& stages) {
  std::string names;
  std::vector<std::int64_t> steps;
  std::vector<double> sim_seconds, wall_seconds;
  for (const StageRecord& s : stages) {
    names += s.name + "\n";
    steps.push_back(s.steps);
    sim_seconds.push_back(s.sim_seconds);
    wall_seconds.push_back(s.wall_seconds);
  }
  ar.text("run.stage_names", names);
  ar.array("run/stages/steps", steps);
  ar.array("run/stages/sim_seconds", sim_seconds);
  ar.array("run/stages/wall_seconds", wall_seconds);
}

template <class Archive> void read_stages(Archive& ar, std::vector<StageRecord>& stages) {
  std::string names;
  std::vector<std::int64_t> steps;
  std::vector<double> sim_seconds, wall_seconds;
  ar.text("run.stage_names", names);
  ar.array("run/stages/steps", steps);
  ar.array("run/stages/sim_seconds", sim_seconds);
  ar.array("run/stages/wall_seconds", wall_seconds);
  stages.clear();
  std::size_t start = 0;
  for (std::size_t k = 0; k < steps.size(); ++k) {
    const std::size_t end = names.find('\n', start);
    if (end == std::string::npos || sim_seconds.size() != steps.size() ||
        wall_seconds.size() != steps.size())
      return ar.require(false, "the stage records are inconsistent");
    stages.push_back({names.substr(start, end - start), steps[k], sim_seconds[k],
                      wall_seconds[k], {}});
    start = end + 1;
  }
}

// An array read as stored into the type held in memory: integers must fit
// (doubles read into floats round, as the floats were made).
template <class Archive, class Stored, class V>
void assign_stored(Archive& ar, const std::string& name, const std::vector<Stored>& stored, V& v) {
  using T = typename V::value_type;
  if constexpr (std::is_integral_v<T>)
    for (const Stored value : stored)
      if (!std::in_range<T>(value))
        ar.corrupt(fmt::format("'{}' holds {}, out of range", name, value));
  v.assign(stored.begin(), stored.end());
}

// The ledger at each finished stage's end: one array per term, a value per
// stage (R is RunRecord or const RunRecord).
template <class Archive, class R> void visit_stage_energies(Archive& ar, R& record) {
  constexpr std::size_t kTerms = 7;
  static constexpr const char* kNames[kTerms] = {
      "run/stages/work_boundary",       "run/stages/dissipated_viscous",
      "run/stages/dissipated_friction", "run/stages/dissipated_damping",
      "run/stages/energy_kinetic",      "run/stages/energy_elastic",
      "run/stages/initial_energy"};
  const auto terms_of = [](auto& e) {
    return std::array{&e.ledger.work_boundary,      &e.ledger.dissipated_viscous,
                      &e.ledger.dissipated_friction, &e.ledger.dissipated_damping,
                      &e.kinetic,                    &e.elastic,
                      &e.initial};
  };
  for (std::size_t t = 0; t < kTerms; ++t) {
    std::vector<double> values;
    for (auto& stage : record.stages) values.push_back(*terms_of(stage.energy)[t]);
    ar.array(kNames[t], values);
    ar.require(values.size() == record.stages.size(), "the stage records are inconsistent");
    if constexpr (!std::is_const_v<R>)
      for (std::size_t k = 0; k < record.stages.size(); ++k)
        *terms_of(record.stages[k].energy)[t] = values[k];
  }
}

// The stage records' points: only in a run of a [[stage]] list, whose
// records have them (a reference run's checkpoint is what it was before).
template <class Archive, class R> void visit_stage_points(Archive& ar, R& record) {
  const bool present = std::any_of(record.stages.begin(), record.stages.end(),
                                   [](const StageRecord& s) { return !std::isnan(s.end.sigma_z); });
  ar.optional("run/stages/end_sigma_z", present, [&] {
    const auto fields_of = [](auto& s) {
      return std::array{&s.end.sigma_z,    &s.end.eps_z,    &s.end.eps_v,  &s.window.sigma_z,
                        &s.window.eps_z,   &s.window.eps_v, &s.recovery_strain};
    };
    static constexpr const char* kNames[] = {
        "run/stages/end_sigma_z",    "run/stages/end_eps_z",    "run/stages/end_eps_v",
        "run/stages/window_sigma_z", "run/stages/window_eps_z", "run/stages/window_eps_v",
        "run/stages/recovery_strain"};
    for (std::size_t t = 0; t < std::size(kNames); ++t) {
      std::vector<double> values;
      for (auto& stage : record.stages) values.push_back(*fields_of(stage)[t]);
      ar.array(kNames[t], values);
      ar.require(values.size() == record.stages.size(), "the stage records are inconsistent");
      if constexpr (!std::is_const_v<R>)
        for (std::size_t k = 0; k < record.stages.size(); ++k) *fields_of(record.stages[k])[t] = values[k];
    }
  });
}

// What the laws besides the linear one carry, only in a checkpoint of a run
// that has them (whose config says so; the checks hold the two together):
// a checkpoint of the linear law without rolling resistance is field for
// field what it was before these laws. Hertz-Mindlin: the tangential
// dashpot's part of each slot (the last overlap is pairs/overlap). Rolling
// resistance: each slot's torques, the ledger's term and its value at each
// finished stage. Yade's shear geometry: each pair slot's last normal. (And
// so, alike, a periodic cell's state.)
template <class Archive, class S, class R> void visit_law_state(Archive& ar, S& sim, R& record) {
  ar.optional("pairs/tdx", sim.pairs.law.hertz_mindlin, [&] {
    ar.array("pairs/tdx", sim.pairs.tdx);
    ar.array("pairs/tdy", sim.pairs.tdy);
    ar.array("pairs/tdz", sim.pairs.tdz);
    ar.array("wall_contacts/tdx", sim.wall_contacts.tdx);
    ar.array("wall_contacts/tdy", sim.wall_contacts.tdy);
    ar.array("wall_contacts/tdz", sim.wall_contacts.tdz);
  });
  ar.optional("pairs/mrx", sim.pairs.law.rolling(), [&] {
    ar.array("pairs/mrx", sim.pairs.mrx);
    ar.array("pairs/mry", sim.pairs.mry);
    ar.array("pairs/mrz", sim.pairs.mrz);
    ar.array("pairs/rdx", sim.pairs.rdx);
    ar.array("pairs/rdy", sim.pairs.rdy);
    ar.array("pairs/rdz", sim.pairs.rdz);
    ar.array("wall_contacts/mrx", sim.wall_contacts.mrx);
    ar.array("wall_contacts/mry", sim.wall_contacts.mry);
    ar.array("wall_contacts/mrz", sim.wall_contacts.mrz);
    ar.array("wall_contacts/rdx", sim.wall_contacts.rdx);
    ar.array("wall_contacts/rdy", sim.wall_contacts.rdy);
    ar.array("wall_contacts/rdz", sim.wall_contacts.rdz);
    ar.value("energy/dissipated_rolling", sim.energy.dissipated_rolling);
    std::vector<double> stages;
    for (auto& stage : record.stages) stages.push_back(stage.energy.ledger.dissipated_rolling);
    ar.array("run/stages/dissipated_rolling", stages);
    ar.require(stages.size() == record.stages.size(), "the stage records are inconsistent");
    if constexpr (!std::is_const_v<R>)
      for (std::size_t k = 0; k < record.stages.size(); ++k)
        record.stages[k].energy.ledger.dissipated_rolling = stages[k];
  });
  ar.optional("pairs/nox", sim.pairs.law.yade_shear, [&] {
    ar.array("pairs/nox", sim.pairs.nox);
    ar.array("pairs/noy", sim.pairs.noy);
    ar.array("pairs/noz", sim.pairs.noz);
  });
  // A periodic cell: the box's velocity gradient over the coming step, the
  // kinetic stress the servo weighs next, and each pair slot's image shift
  // (the faces are the walls above).
  ar.optional("cell/velocity_gradient", sim.cell.periodic, [&] {
    ar.array("cell/velocity_gradient", sim.cell.velocity_gradient);
    ar.array("cell/kinetic_stress", sim.cell.kinetic_stress);
    ar.template array_as<double>("pairs/sx", sim.pairs.sx);
    ar.template array_as<double>("pairs/sy", sim.pairs.sy);
    ar.template array_as<double>("pairs/sz", sim.pairs.sz);
  });
}

// The whole state but the neighbour list's private part. S is Simulation or
// const Simulation (and P, R, M alike const or not).
template <class Archive, class S, class P, class R, class M>
void visit_state(Archive& ar, S& sim, P& protocol, R& record, M& masses) {
  auto& p = sim.particles;
  ar.array("particles/x", p.x);
  ar.array("particles/y", p.y);
  ar.array("particles/z", p.z);
  ar.array("particles/vx", p.vx);
  ar.array("particles/vy", p.vy);
  ar.array("particles/vz", p.vz);
  ar.array("particles/wx", p.wx);
  ar.array("particles/wy", p.wy);
  ar.array("particles/wz", p.wz);
  // The last step's contact forces and torques: derived from the slots, so a
  // restart does not need them, but the file keeps them for its readers.
  // Written as summed now; on reading, the copy is dropped.
  ParticleForces forces;
  if constexpr (std::is_const_v<S>) forces = sum_forces(p, sim.pairs, sim.wall_contacts);
  ar.array("particles/fx", forces.fx);
  ar.array("particles/fy", forces.fy);
  ar.array("particles/fz", forces.fz);
  ar.array("particles/tx", forces.tx);
  ar.array("particles/ty", forces.ty);
  ar.array("particles/tz", forces.tz);
  ar.array("particles/radius", p.radius);
  ar.array("particles/mass", masses.mass);
  ar.array("particles/inertia", masses.inertia);
  ar.template array_as<std::int64_t>("particles/id", p.id);

  auto& pc = sim.pairs;
  ar.array("pairs/a", pc.a);
  ar.array("pairs/b", pc.b);
  ar.per_slot("pairs/kn", pc.kn, pc.alike ? &pc.alike->kn : nullptr, pc.size());
  ar.value("pairs/tangential_ratio", pc.law.tangential_ratio);
  ar.per_slot("pairs/cn", pc.cn, pc.alike ? &pc.alike->cn : nullptr, pc.size());
  ar.array("pairs/ftx", pc.ftx);
  ar.array("pairs/fty", pc.fty);
  ar.array("pairs/ftz", pc.ftz);
  ar.array("pairs/overlap", pc.overlap);
  ar.array("pairs/fx", pc.fx);
  ar.array("pairs/fy", pc.fy);
  ar.array("pairs/fz", pc.fz);
  ar.array("pairs/mx", pc.mx);
  ar.array("pairs/my", pc.my);
  ar.array("pairs/mz", pc.mz);
  ar.array("pairs/a_begin", pc.a_begin);
  ar.array("pairs/b_begin", pc.b_begin);
  ar.array("pairs/b_slot", pc.b_slot);

  auto& wc = sim.wall_contacts;
  ar.array("wall_contacts/particle", wc.particle);
  ar.template array_as<std::int8_t>("wall_contacts/wall", wc.wall);
  ar.per_slot("wall_contacts/kn", wc.kn, wc.alike ? &wc.alike->kn : nullptr, wc.size());
  ar.value("wall_contacts/tangential_ratio", wc.law.tangential_ratio);
  ar.per_slot("wall_contacts/cn", wc.cn, wc.alike ? &wc.alike->cn : nullptr, wc.size());
  ar.array("wall_contacts/ftx", wc.ftx);
  ar.array("wall_contacts/fty", wc.fty);
  ar.array("wall_contacts/ftz", wc.ftz);
  ar.array("wall_contacts/overlap", wc.overlap);
  ar.array("wall_contacts/normal_force", wc.normal_force);
  ar.array("wall_contacts/fx", wc.fx);
  ar.array("wall_contacts/fy", wc.fy);
  ar.array("wall_contacts/fz", wc.fz);
  ar.array("wall_contacts/mx", wc.mx);
  ar.array("wall_contacts/my", wc.my);
  ar.array("wall_contacts/mz", wc.mz);
  ar.array("wall_contacts/particle_begin", wc.particle_begin);

  for (int w = 0; w < 6; ++w) {
    auto& wall = sim.cell.wall(w);
    const std::string g = fmt::format("walls/{}/", w);
    ar.value(g + "mode", wall.mode);
    ar.value(g + "position", wall.position);
    ar.value(g + "velocity", wall.velocity);
    ar.value(g + "normal_force", wall.normal_force);
    ar.value(g + "stiffness", wall.stiffness);
    ar.value(g + "damping", wall.damping);
    ar.value(g + "translation", wall.translation);
  }

  ar.value("simulation/young", sim.material.young);
  ar.value("simulation/tangential_ratio", sim.material.tangential_ratio);
  ar.value("simulation/damping_ratio", sim.material.damping_ratio);
  ar.value("simulation/wall_young", sim.material.wall_young);
  ar.value("simulation/servo_stress_damping", sim.servo.stress_damping);
  ar.value("simulation/servo_memory", sim.servo.memory);
  ar.value("simulation/servo_max_velocity", sim.servo.max_velocity);
  ar.value("simulation/servo_count_dashpots", sim.servo.count_dashpots);
  ar.value("simulation/dt", sim.dt);
  ar.value("simulation/local_damping", sim.local_damping);
  ar.value("simulation/friction", sim.friction);
  ar.value("simulation/wall_friction", sim.wall_friction);
  ar.array("simulation/target_stress", sim.target_stress);
  ar.array("simulation/strain_increment", sim.strain_increment);
  ar.value("simulation/strain_lag", sim.strain_lag);
  ar.value("simulation/step", sim.step);

  // The stage under its name of checkpoint format 1, "phase".
  ar.value("protocol/phase", protocol.stage);
  ar.value("protocol/finished", protocol.finished);
  ar.value("protocol/past_point_a", protocol.past_point_a);
  ar.value("protocol/next_stage_pending", protocol.next_stage_pending);
  // A [[stage]] list's place, a vibration's mean stress and a shear's
  // recovery: only where they tell more than the fields above (a state
  // without them reads as the reference's stages have them, read_parts).
  ar.optional("protocol/stage_index", protocol.stage_index != reference_stage_index(protocol),
              [&] { ar.value("protocol/stage_index", protocol.stage_index); });
  ar.optional("protocol/vibration_sigma_z",
              protocol.stage == Stage::Vibration && protocol.vibration_sigma_z != protocol.sigma_z_a,
              [&] { ar.value("protocol/vibration_sigma_z", protocol.vibration_sigma_z); });
  ar.optional("protocol/recovery_from_eps_z",
              protocol.recovery_from_eps_z != 0.0 || protocol.recovery_strain != -1.0, [&] {
    ar.value("protocol/recovery_from_eps_z", protocol.recovery_from_eps_z);
    ar.value("protocol/recovery_strain", protocol.recovery_strain);
  });
  // Only once set (compaction.approach_max_velocity): a state without it
  // reads as not approaching, and is field for field what it was before.
  ar.optional("protocol/approaching", protocol.approaching,
              [&] { ar.value("protocol/approaching", protocol.approaching); });
  // Only once an axial_stress vibration has begun: its amplitude's gain and
  // the period in progress (a state without them is field for field what
  // it was before).
  ar.optional("protocol/stress_gain",
              protocol.stress_amplitude != ProtocolState::StressAmplitude{}, [&] {
                auto& a = protocol.stress_amplitude;
                ar.value("protocol/stress_gain", a.gain);
                ar.value("protocol/stress_gain_period", a.period);
                ar.value("protocol/stress_gain_sin_sum", a.sin_sum);
                ar.value("protocol/stress_gain_cos_sum", a.cos_sum);
                ar.value("protocol/stress_gain_steps", a.steps);
              });
  ar.value("protocol/phase_start_step", protocol.stage_start_step);
  ar.array("protocol/reference_length", protocol.reference_length);
  ar.value("protocol/compaction_stress_error", protocol.compaction_stress_error);
  ar.value("protocol/compaction_unbalanced", protocol.compaction_unbalanced);
  ar.value("protocol/sigma_z_a", protocol.sigma_z_a);
  ar.value("protocol/eps_v_a", protocol.eps_v_a);
  ar.value("protocol/eps_z_a", protocol.eps_z_a);
  ar.value("protocol/window_sum", protocol.window_sum);
  ar.value("protocol/window_steps", protocol.window_steps);
  ar.value("protocol/lateral_sum", protocol.lateral_sum);
  ar.value("protocol/lateral_steps", protocol.lateral_steps);
  ar.value("protocol/lateral_mean_shear", protocol.lateral_mean_shear);

  ar.stages(record.stages);
  ar.value("run/stage_first_step", record.stage_first_step);
  ar.value("run/stage_wall_seconds", record.stage_wall_seconds);
  ar.value("run/wall_seconds", record.wall_seconds);
  ar.value("run/series_rows", record.series_rows);
  // Format 3: the energy ledger, the statistics of A and B (with the window
  // of the permanent strains), the vibration period in progress. A format-2 state has none of them: its run keeps
  // them from the state it continues at.
  ar.since(3, [&] {
    ar.template array_as<double>("pairs/dashpot", sim.pairs.dashpot);
    ar.template array_as<double>("wall_contacts/dashpot", sim.wall_contacts.dashpot);
    ar.value("energy/work_boundary", sim.energy.work_boundary);
    ar.value("energy/dissipated_viscous", sim.energy.dissipated_viscous);
    ar.value("energy/dissipated_friction", sim.energy.dissipated_friction);
    ar.value("energy/dissipated_damping", sim.energy.dissipated_damping);
    ar.value("protocol/window_eps_z_sum", protocol.window_eps_z_sum);
    ar.value("protocol/window_eps_v_sum", protocol.window_eps_v_sum);
    ar.value("run/initial_energy", record.initial_energy);
    visit_stage_energies(ar, record);
    ar.value("run/period_rows", record.period_rows);
    ar.array("run/network_at_a", record.network_at_a);
    ar.array("run/network_window_sum", record.network_window_sum);
    ar.value("run/network_window_samples", record.network_window_samples);
    ar.value("run/period/index", record.period.period);
    ar.array("run/period/t", record.period.t);
    ar.array("run/period/sigma_z", record.period.sigma_z);
    ar.array("run/period/eps_z", record.period.eps_z);
    ar.array("run/period/eps_v", record.period.eps_v);
    ar.array("run/period/sliding_fraction", record.period.sliding_fraction);
    ar.array("run/period/fabric_anisotropy", record.period.fabric_anisotropy);
  });
  // The field's variables at A, in B's window and in the period in
  // progress: only once recorded (a state of an older version has none).
  ar.optional("run/field_at_a", !record.field_at_a.empty(),
              [&] { ar.array("run/field_at_a", record.field_at_a); });
  ar.optional("run/field_window_sum", !record.field_window_sum.empty(),
              [&] { ar.array("run/field_window_sum", record.field_window_sum); });
  ar.optional("run/settled_periods", record.settled.count > 0, [&] {
    ar.value("run/settled_periods", record.settled.count);
    ar.value("run/settled_strain_amplitude_sum", record.settled.strain_amplitude);
    ar.value("run/settled_dynamic_modulus_sum", record.settled.dynamic_modulus);
    ar.value("run/settled_loss_factor_sum", record.settled.loss_factor);
  });
  ar.optional("run/period/granular_temperature", !record.period.granular_temperature.empty(), [&] {
    ar.array("run/period/granular_temperature", record.period.granular_temperature);
    ar.array("run/period/inertial_number", record.period.inertial_number);
  });
  visit_law_state(ar, sim, record);
  visit_stage_points(ar, record);
}

// The neighbour list's private state goes through a plain struct.
struct NeighborState {
  double skin = 0.0;
  std::int64_t reorder_every = 0;
  NeighborList::LastBuild last;
};

template <class Archive, class N> void visit_neighbors(Archive& ar, N& n) {
  ar.value("neighbors/skin", n.skin);
  ar.value("neighbors/reorder_every", n.reorder_every);
  ar.template array_as<double>("neighbors/x", n.last.x);
  ar.template array_as<double>("neighbors/y", n.last.y);
  ar.template array_as<double>("neighbors/z", n.last.z);
  ar.array("neighbors/walls", n.last.walls);
  ar.value("neighbors/builds", n.last.builds);
}

// Everything a reader takes from an archive, in the schema's one order,
// before the checks (checkpoint_checks.hpp) make it a Checkpoint.
struct CheckpointParts {
  Labels labels;
  Checkpoint checkpoint;
  SphereMasses masses;
  NeighborState neighbors;
};

template <class Archive> CheckpointParts read_parts(Archive& ar) {
  CheckpointParts parts;
  visit_labels(ar, parts.labels);
  Checkpoint& c = parts.checkpoint;
  c.protocol.stage_index = -1;  // absent: as the reference's stages imply
  c.protocol.vibration_sigma_z = NAN;
  visit_state(ar, c.sim, c.protocol, c.record, parts.masses);
  if (c.protocol.stage_index < 0) c.protocol.stage_index = reference_stage_index(c.protocol);
  if (std::isnan(c.protocol.vibration_sigma_z)) c.protocol.vibration_sigma_z = c.protocol.sigma_z_a;
  visit_neighbors(ar, parts.neighbors);
  return parts;
}

}  // namespace vt
