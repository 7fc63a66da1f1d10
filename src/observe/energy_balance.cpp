#include "observe/energy_balance.hpp"

#include <cmath>

namespace vt {

namespace {

double squared(double x, double y, double z) { return x * x + y * y + z * z; }

// Adds one kind of slots' stored energy, slot by slot, to `energy`;
// `r_star(c)` is slot c's effective radius (the rolling spring's k_t R*^2).
template <class Contacts, class RStar>
void add_stored_energy(const Contacts& contacts, RStar&& r_star, double& energy) {
  const SlotLaw& law = contacts.law;
  for (std::size_t c = 0; c < contacts.size(); ++c) {
    if (!(contacts.overlap[c] > 0.0)) continue;
    const double kn = contacts.normal_stiffness(c), kt = contacts.tangential_stiffness_now(c);
    const double u = contacts.overlap[c];
    if (law.hertz_mindlin) {
      // 2/5 K u^(5/2), and the tangential spring, F_t plus its dashpot's part.
      const double s_sq = squared(contacts.ftx[c] + contacts.tdx[c],
                                  contacts.fty[c] + contacts.tdy[c],
                                  contacts.ftz[c] + contacts.tdz[c]);
      energy += 0.4 * kn * u * u * std::sqrt(u) + (kt > 0.0 ? 0.5 * s_sq / kt : 0.0);
    } else {
      const double ft_sq = squared(contacts.ftx[c], contacts.fty[c], contacts.ftz[c]);
      energy += 0.5 * kn * u * u + (kt > 0.0 ? 0.5 * ft_sq / kt : 0.0);
    }
    if (law.rolling()) {
      const double kr = kt * r_star(c) * r_star(c);
      const double m_sq = squared(contacts.mrx[c] + contacts.rdx[c],
                                  contacts.mry[c] + contacts.rdy[c],
                                  contacts.mrz[c] + contacts.rdz[c]);
      energy += kr > 0.0 ? 0.5 * m_sq / kr : 0.0;
    }
  }
}

}  // namespace

double elastic_energy(const Simulation& sim) {
  const auto& radius = sim.particles.radius;
  const auto& pc = sim.pairs;
  const auto& wc = sim.wall_contacts;
  double energy = 0.0;
  add_stored_energy(
      pc,
      [&](std::size_t c) {
        const double ra = radius[as_size(pc.a[c])], rb = radius[as_size(pc.b[c])];
        return ra * rb / (ra + rb);
      },
      energy);
  add_stored_energy(wc, [&](std::size_t c) { return radius[as_size(wc.particle[c])]; }, energy);
  return energy;
}

double EnergyBalance::closure_error() const {
  const double w = ledger.work_boundary;
  if (w == 0.0) return 0.0;
  return (w - (kinetic + elastic - initial) - ledger.dissipated_viscous -
          ledger.dissipated_friction - ledger.dissipated_damping - ledger.dissipated_rolling) /
         w;
}

}  // namespace vt
