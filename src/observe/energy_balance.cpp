#include "observe/energy_balance.hpp"

namespace vt {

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
