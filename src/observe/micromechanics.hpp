// The contact network of a state (docs/model.md section 7): mechanical coordination and
// rattlers (Thornton 2000), the share of sliding contacts, and the fabric of
// the contact normals and of the normal forces, for all, strong and weak
// touching sphere pairs. Computed when the run samples, in one pass over the
// pair slots in slot order (no dependence on the thread count).
#pragma once

#include <array>
#include <cstddef>
#include <vector>

namespace vt {

struct Simulation;

// A symmetric second-order tensor: xx, yy, zz, xy, yz, zx.
using SymmetricTensor = std::array<double, 6>;

// The fabric of a set of unit normals, F_ij = mean of w n_i n_j with weights
// w of mean 1 (all 1 for the contact fabric, F_n / mean F_n for the force
// fabric): its anisotropy a = sqrt((2/3) a_ij a_ij) of the deviator
// a_ij = (15/2)(F_ij - delta_ij / 3), and F_zz.
struct Fabric {
  double anisotropy = 0.0;
  double zz = 0.0;
};
Fabric fabric_of(const SymmetricTensor& sum_w_nn, double sum_w);

struct Network {
  double mechanical_coordination = 0.0;  // (2 C - N_1) / (N - N_0 - N_1)
  double rattler_fraction = 0.0;         // (N_0 + N_1) / N, walls counted as contacts
  double sliding_fraction = 0.0;         // of the touching pairs, |F_t| at mu |F_n|
  double sliding_fraction_strong = 0.0;  // of those with F_n above the mean
  Fabric contacts, contacts_strong, contacts_weak;  // fabric of the normals
  Fabric forces, forces_strong, forces_weak;        // fabric weighted by F_n / mean F_n
};

// The network of the touching pairs of `sim`, with `friction` the Coulomb
// coefficient in force.
Network analyze_network(const Simulation& sim, double friction);

}  // namespace vt
