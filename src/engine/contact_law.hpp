// The contact law of docs/model.md section 2: linear springs in series, a viscous normal
// dashpot, and an incremental tangential force capped by Coulomb friction.
// Following Yade's split, the per-contact constants are computed once when a
// contact is created (`pair_stiffness`, `wall_stiffness`: Yade's Ip2) and the
// force law is applied every step (contact_kernel.hpp: Yade's Law2).
#pragma once

#include <cmath>

namespace vt {

struct Material {
  double young = 1e8;             // E_N of the particles, Pa
  double tangential_ratio = 0.3;  // E_T / E_N, particles and walls alike
  double damping_ratio = 0.3;     // beta_n
  double wall_young = 1e8;        // E_N of the walls, Pa
  // The dashpot on v_n (R_a + R_b) / (R_a + R_b - u_n), Yade's incident
  // velocity (particles.dashpot = "yade"); false: on v_n (docs/model.md section 2).
  bool yade_dashpot = false;
};

struct ContactConstants {
  double normal_stiffness;      // k_n, N/m
  double tangential_stiffness;  // k_t, N/m
  double normal_damping;        // c_n, N s/m
};

// Two springs in series, reference length the diameter:
// k = 2 E_a R_a E_b R_b / (E_a R_a + E_b R_b).
inline double series_stiffness(double ea_ra, double eb_rb) {
  return 2.0 * ea_ra * eb_rb / (ea_ra + eb_rb);
}

inline ContactConstants contact_constants(double ea_ra, double eb_rb, double damping_mass,
                                          const Material& m) {
  const double kn = series_stiffness(ea_ra, eb_rb);
  // E_T = ratio E_N on both sides, so the series k_t is ratio k_n.
  return {kn, m.tangential_ratio * kn, 2.0 * m.damping_ratio * std::sqrt(damping_mass * kn)};
}

// Sphere-sphere: the damping mass is the reduced mass.
inline ContactConstants pair_constants(double ra, double rb, double ma, double mb,
                                       const Material& m) {
  return contact_constants(m.young * ra, m.young * rb, ma * mb / (ma + mb), m);
}

// Sphere-wall: the wall side uses the sphere's radius and the wall's modulus;
// the damping mass is the sphere's own.
inline ContactConstants wall_constants(double r, double mass, const Material& m) {
  return contact_constants(m.wall_young * r, m.young * r, mass, m);
}

}  // namespace vt
