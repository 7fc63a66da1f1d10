#include "observe/macroscopic.hpp"

#include <cmath>
#include <numbers>

#include "engine/force_sum.hpp"

namespace vt {

double unbalanced_force(const Simulation& sim) {
  const Particles& p = sim.particles;
  // Summed block by block: compaction asks for this every step near its end.
  double resultant = 0.0;
  for_each_force_block(p, sim.pairs, sim.wall_contacts, 0, p.size(),
                       [&](std::size_t first, std::size_t last, const ForceBlock& f) {
                         for (std::size_t k = 0; k < last - first; ++k)
                           resultant += std::sqrt(f.fx[k] * f.fx[k] + f.fy[k] * f.fy[k] +
                                                  f.fz[k] * f.fz[k]);
                       });
  double contact = 0.0;
  std::size_t contacts = 0;
  const PairContacts& pc = sim.pairs;
  for (std::size_t c = 0; c < pc.size(); ++c)
    if (pc.overlap[c] > 0.0) {
      contact += std::sqrt(pc.fx[c] * pc.fx[c] + pc.fy[c] * pc.fy[c] + pc.fz[c] * pc.fz[c]);
      ++contacts;
    }
  const WallContacts& wc = sim.wall_contacts;
  for (std::size_t c = 0; c < wc.size(); ++c)
    if (wc.overlap[c] > 0.0) {
      contact += std::sqrt(wc.fx[c] * wc.fx[c] + wc.fy[c] * wc.fy[c] + wc.fz[c] * wc.fz[c]);
      ++contacts;
    }
  if (contacts == 0 || contact == 0.0 || p.size() == 0) return INFINITY;
  return (resultant / static_cast<double>(p.size())) / (contact / static_cast<double>(contacts));
}

double friction_angle(double sigma_axial, double confining) {
  return std::asin((sigma_axial - confining) / (sigma_axial + confining));
}

Macroscopic measure(const Simulation& sim, const std::array<double, 3>& reference_length,
                    double confining_pressure) {
  Macroscopic d;
  for (int axis = 0; axis < 3; ++axis) {
    const auto k = static_cast<std::size_t>(axis);
    d.stress[k] = sim.cell.stress(axis);
    d.strain[k] = std::log(sim.cell.length(axis) / reference_length[k]);
  }
  d.volumetric_strain = d.strain[0] + d.strain[1] + d.strain[2];
  d.deviatoric_stress = d.stress[2] - confining_pressure;
  d.mean_stress = (d.stress[0] + d.stress[1] + d.stress[2]) / 3.0;
  d.friction_angle = friction_angle(d.stress[2], confining_pressure);
  d.unbalanced_force = unbalanced_force(sim);

  std::size_t touching = 0;
  for (std::size_t c = 0; c < sim.pairs.size(); ++c) touching += sim.pairs.overlap[c] > 0.0;
  const Particles& p = sim.particles;
  const double n = static_cast<double>(p.size());
  d.coordination_number = n > 0 ? 2.0 * static_cast<double>(touching) / n : 0.0;

  double solid = 0.0;
  for (std::size_t i = 0; i < p.size(); ++i)
    solid += 4.0 / 3.0 * std::numbers::pi * p.radius[i] * p.radius[i] * p.radius[i];
  d.porosity = 1.0 - solid / sim.cell.volume();
  d.kinetic_energy = kinetic_energy(p);
  return d;
}

double kinetic_energy(const Particles& p) {
  double kinetic = 0.0;
  for (std::size_t i = 0; i < p.size(); ++i)
    kinetic += 0.5 * p.mass(i) * (p.vx[i] * p.vx[i] + p.vy[i] * p.vy[i] + p.vz[i] * p.vz[i]) +
               0.5 * p.inertia(i) * (p.wx[i] * p.wx[i] + p.wy[i] * p.wy[i] + p.wz[i] * p.wz[i]);
  return kinetic;
}

}  // namespace vt
