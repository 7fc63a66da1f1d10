#include "observe/micromechanics.hpp"

#include <cmath>

#include "engine/simulation.hpp"

namespace vt {

Fabric fabric_of(const SymmetricTensor& sum_w_nn, double sum_w) {
  if (!(sum_w > 0.0)) return {};
  SymmetricTensor f;
  for (std::size_t k = 0; k < 6; ++k) f[k] = sum_w_nn[k] / sum_w;
  // The deviator of F, times 15/2; the off-diagonal terms count twice in
  // a_ij a_ij.
  const double trace = f[0] + f[1] + f[2];
  double squares = 0.0;
  for (std::size_t k = 0; k < 3; ++k) {
    const double a = 7.5 * (f[k] - trace / 3.0);
    squares += a * a;
  }
  for (std::size_t k = 3; k < 6; ++k) squares += 2.0 * (7.5 * f[k]) * (7.5 * f[k]);
  return {std::sqrt(2.0 / 3.0 * squares), f[2]};
}

namespace {

// A touching pair's unit normal and its signed normal force.
struct PairContact {
  double nx, ny, nz, fn;
  bool sliding;
};

// Accumulates the fabric sums of a set of contacts.
struct FabricSums {
  SymmetricTensor nn{}, weighted{};
  double count = 0.0, weight = 0.0;
  void add(const PairContact& c, double w) {
    const SymmetricTensor outer{c.nx * c.nx, c.ny * c.ny, c.nz * c.nz,
                                c.nx * c.ny, c.ny * c.nz, c.nz * c.nx};
    for (std::size_t k = 0; k < 6; ++k) {
      nn[k] += outer[k];
      weighted[k] += w * outer[k];
    }
    count += 1.0;
    weight += w;
  }
};

}  // namespace

Network analyze_network(const Simulation& sim, double friction) {
  const PairContacts& pc = sim.pairs;
  const Particles& p = sim.particles;
  const std::size_t n = p.size();
  std::vector<int> contacts(n, 0);
  std::vector<PairContact> touching;
  touching.reserve(pc.size());
  double fn_sum = 0.0;
  for (std::size_t c = 0; c < pc.size(); ++c) {
    if (!(pc.overlap[c] > 0.0)) continue;
    const auto a = as_size(pc.a[c]), b = as_size(pc.b[c]);
    ++contacts[a];
    ++contacts[b];
    // The normal of the positions now; the slot's forces are those of the
    // last step, a step's motion earlier (the direction moves by ~1e-9).
    double dx = p.x[b] - p.x[a], dy = p.y[b] - p.y[a], dz = p.z[b] - p.z[a];
    if (pc.periodic) {  // to b's image that a touches
      dx += static_cast<double>(pc.sx[c]) * sim.cell.length(0);
      dy += static_cast<double>(pc.sy[c]) * sim.cell.length(1);
      dz += static_cast<double>(pc.sz[c]) * sim.cell.length(2);
    }
    const double inv = 1.0 / std::sqrt(dx * dx + dy * dy + dz * dz);
    const double nx = dx * inv, ny = dy * inv, nz = dz * inv;
    const double fnx = pc.fx[c] - pc.ftx[c], fny = pc.fy[c] - pc.fty[c], fnz = pc.fz[c] - pc.ftz[c];
    const double fn = fnx * nx + fny * ny + fnz * nz;
    const double ft = std::sqrt(pc.ftx[c] * pc.ftx[c] + pc.fty[c] * pc.fty[c] +
                                pc.ftz[c] * pc.ftz[c]);
    touching.push_back({nx, ny, nz, fn, ft >= (1.0 - 1e-9) * friction * std::abs(fn)});
    fn_sum += fn;
  }
  const WallContacts& wc = sim.wall_contacts;
  for (std::size_t c = 0; c < wc.size(); ++c)
    if (wc.overlap[c] > 0.0) ++contacts[as_size(wc.particle[c])];

  Network net;
  double none = 0.0, one = 0.0;
  for (const int k : contacts) {
    none += k == 0 ? 1.0 : 0.0;
    one += k == 1 ? 1.0 : 0.0;
  }
  const double pairs = static_cast<double>(touching.size()), count = static_cast<double>(n);
  if (count > none + one) net.mechanical_coordination = (2.0 * pairs - one) / (count - none - one);
  if (n > 0) net.rattler_fraction = (none + one) / count;
  if (touching.empty()) return net;

  const double fn_mean = fn_sum / pairs;
  FabricSums all, strong, weak;
  double sliding = 0.0, sliding_strong = 0.0;
  for (const PairContact& c : touching) {
    const bool is_strong = c.fn > fn_mean;
    const double w = fn_mean != 0.0 ? c.fn / fn_mean : 1.0;
    all.add(c, w);
    (is_strong ? strong : weak).add(c, w);
    sliding += c.sliding ? 1.0 : 0.0;
    sliding_strong += c.sliding && is_strong ? 1.0 : 0.0;
  }
  net.sliding_fraction = sliding / pairs;
  net.sliding_fraction_strong = strong.count > 0.0 ? sliding_strong / strong.count : 0.0;
  net.contacts = fabric_of(all.nn, all.count);
  net.contacts_strong = fabric_of(strong.nn, strong.count);
  net.contacts_weak = fabric_of(weak.nn, weak.count);
  net.forces = fabric_of(all.weighted, all.weight);
  net.forces_strong = fabric_of(strong.weighted, strong.weight);
  net.forces_weak = fabric_of(weak.weighted, weak.weight);
  return net;
}

}  // namespace vt
