#include "vibrotriax/energy_ledger.hpp"

#include "vibrotriax/simulation.hpp"

namespace vt {

namespace {

double sum(const AlignedVector<double>& blocks) {
  double total = 0.0;
  for (const double b : blocks) total += b;
  return total;
}

}  // namespace

void StepDissipation::fit(std::size_t particles, std::size_t pair_slots, std::size_t wall_slots) {
  // Zeroed when resized: a block beyond a work-share's end is never written.
  const auto fit_one = [](AlignedVector<double>& v, std::size_t n) {
    if (v.size() != blocks(n)) v.assign(blocks(n), 0.0);
  };
  fit_one(pair_viscous, pair_slots);
  fit_one(pair_friction, pair_slots);
  fit_one(wall_viscous, wall_slots);
  fit_one(wall_friction, wall_slots);
  fit_one(damping, particles);
}

void StepDissipation::add_to(EnergyLedger& ledger) const {
  ledger.dissipated_viscous += sum(pair_viscous) + sum(wall_viscous);
  ledger.dissipated_friction += sum(pair_friction) + sum(wall_friction);
  ledger.dissipated_damping += sum(damping);
}

double elastic_energy(const Simulation& sim) {
  double energy = 0.0;
  const auto add = [&](const auto& contacts) {
    for (std::size_t c = 0; c < contacts.size(); ++c) {
      if (!(contacts.overlap[c] > 0.0)) continue;
      const double kn = contacts.normal_stiffness(c), kt = contacts.tangential_stiffness(c);
      const double u = contacts.overlap[c];
      const double ft_sq = contacts.ftx[c] * contacts.ftx[c] + contacts.fty[c] * contacts.fty[c] +
                           contacts.ftz[c] * contacts.ftz[c];
      energy += 0.5 * kn * u * u + (kt > 0.0 ? 0.5 * ft_sq / kt : 0.0);
    }
  };
  add(sim.pairs);
  add(sim.wall_contacts);
  return energy;
}

double EnergyBalance::closure_error() const {
  const double w = ledger.work_boundary;
  if (w == 0.0) return 0.0;
  return (w - (kinetic + elastic - initial) - ledger.dissipated_viscous -
          ledger.dissipated_friction - ledger.dissipated_damping) /
         w;
}

}  // namespace vt
