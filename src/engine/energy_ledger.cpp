#include "engine/energy_ledger.hpp"

namespace vt {

namespace {

double sum(const AlignedVector<double>& blocks) {
  double total = 0.0;
  for (const double b : blocks) total += b;
  return total;
}

}  // namespace

void StepDissipation::fit(std::size_t particles, std::size_t pair_slots, std::size_t wall_slots,
                          bool rolling, bool periodic) {
  // Zeroed when resized: a block beyond a work-share's end is never written.
  const auto fit_one = [](AlignedVector<double>& v, std::size_t n) {
    if (v.size() != blocks(n)) v.assign(blocks(n), 0.0);
  };
  fit_one(pair_viscous, pair_slots);
  fit_one(pair_friction, pair_slots);
  fit_one(wall_viscous, wall_slots);
  fit_one(wall_friction, wall_slots);
  fit_one(damping, particles);
  fit_one(pair_rolling, rolling ? pair_slots : 0);
  fit_one(wall_rolling, rolling ? wall_slots : 0);
  const auto fit_sums = [](AlignedVector<double>& v, std::size_t n, std::size_t per_block) {
    if (v.size() != per_block * blocks(n)) v.assign(per_block * blocks(n), 0.0);
  };
  fit_sums(pair_stress, periodic ? pair_slots : 0, kStressSums);
  fit_sums(kinetic, periodic ? particles : 0, 3);
}

void StepDissipation::add_to(EnergyLedger& ledger) const {
  ledger.dissipated_viscous += sum(pair_viscous) + sum(wall_viscous);
  ledger.dissipated_friction += sum(pair_friction) + sum(wall_friction);
  ledger.dissipated_damping += sum(damping);
  if (!pair_rolling.empty() || !wall_rolling.empty())
    ledger.dissipated_rolling += sum(pair_rolling) + sum(wall_rolling);
}

}  // namespace vt
