// The contact laws (docs/model.md section 2): the study's linear springs in
// series with a viscous normal dashpot, or Hertz-Mindlin with damping from
// the restitution coefficient; both with an incremental tangential force
// capped by Coulomb friction, and optionally rolling resistance. Following
// Yade's split, the per-contact constants are computed once when a contact
// is created (`pair_constants`, `wall_constants`: Yade's Ip2) and the force
// law is applied every step (contact_kernel.hpp: Yade's Law2).
#pragma once

#include <cmath>
#include <numbers>

namespace vt {

struct Material {
  double young = 1e8;             // E_N of the particles, Pa
  double tangential_ratio = 0.3;  // E_T / E_N, particles and walls alike (linear law)
  // zeta: c_n = 2 zeta sqrt(m k_n) (linear), or 2 sqrt(5/6) zeta sqrt(m S_n)
  // (Hertz-Mindlin), from particles.damping_ratio or the restitution e:
  // zeta = -ln e / sqrt(ln^2 e + pi^2) (damping_ratio_of).
  double damping_ratio = 0.3;
  double wall_young = 1e8;        // E_N of the walls, Pa
  // The dashpot on v_n (R_a + R_b) / (R_a + R_b - u_n), Yade's incident
  // velocity (particles.dashpot = "yade"); false: on v_n (linear law only).
  bool yade_dashpot = false;
  // Yade's ScGeom for the tangential spring (particles.shear_geometry =
  // "yade", with its dashpot): the increment from alpha (v_b - v_a) and the
  // spins at the full radii, the stored force turned about n_old x n and the
  // old normal, unprojected (docs/model.md section 2.1).
  bool yade_shear = false;
  // Hertz-Mindlin (particles.contact_law), with its Poisson ratios and
  // whether the stored tangential force shrinks with the contact on unloading.
  bool hertz_mindlin = false;
  double poisson = 0.3, wall_poisson = 0.3;
  bool mindlin_rescale = true;
  // Rolling resistance: mu_r (0: none) and its viscous part's damping ratio.
  double rolling_friction = 0.0, rolling_damping = 0.0;
};

// The constants of a contact. Linear: k_n, k_t (N/m), c_n (N s/m). Hertz-
// Mindlin: K, T and D with F_n = K u^(3/2) - D u^(1/4) v_n and k_t = T u^(1/2)
// (so the same fields carry the factors of the overlap's powers).
struct ContactConstants {
  double normal_stiffness;
  double tangential_stiffness;
  double normal_damping;
};

// The damping ratio of a restitution coefficient e in (0, 1]: the zeta of a
// linear spring-dashpot whose head-on impact rebounds at e.
inline double damping_ratio_of(double restitution) {
  const double log_e = std::log(restitution);
  return -log_e / std::sqrt(log_e * log_e + std::numbers::pi * std::numbers::pi);
}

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

// Hertz-Mindlin from the effective modulus E* (1/E* = sum (1 - nu^2) / E),
// shear modulus G* (1/G* = sum 2 (2 - nu)(1 + nu) / E), radius R* and mass
// m*: K = 4/3 E* sqrt(R*), T = 8 G* sqrt(R*), and the dashpot of the
// restitution law, 2 sqrt(5/6) zeta sqrt(m* S_n) with S_n = 2 E* sqrt(R* u)
// (LIGGGHTS, LAMMPS's coeff_restitution).
inline ContactConstants hertz_constants(double inverse_e_star, double inverse_g_star,
                                        double r_star, double m_star, const Material& m) {
  const double root_r = std::sqrt(r_star);
  const double e_star = 1.0 / inverse_e_star, g_star = 1.0 / inverse_g_star;
  return {4.0 / 3.0 * e_star * root_r, 8.0 * g_star * root_r,
          2.0 * std::sqrt(5.0 / 6.0) * m.damping_ratio * std::sqrt(m_star * 2.0 * e_star * root_r)};
}

// A material's share of 1/E* and of 1/G*.
inline double compliance(double young, double poisson) { return (1.0 - poisson * poisson) / young; }
inline double shear_compliance(double young, double poisson) {
  return 2.0 * (2.0 - poisson) * (1.0 + poisson) / young;
}

// The tangential dashpot of Hertz-Mindlin over the normal one: the same law
// with S_t = 8 G* a for S_n = 2 E* a, so sqrt(4 G* / E*).
inline double hertz_tangential_damping_ratio(double inverse_e_star, double inverse_g_star) {
  return std::sqrt(4.0 * inverse_e_star / inverse_g_star);
}

// Sphere-sphere: the damping mass is the reduced mass.
inline ContactConstants pair_constants(double ra, double rb, double ma, double mb,
                                       const Material& m) {
  if (m.hertz_mindlin)
    return hertz_constants(2.0 * compliance(m.young, m.poisson),
                           2.0 * shear_compliance(m.young, m.poisson), ra * rb / (ra + rb),
                           ma * mb / (ma + mb), m);
  return contact_constants(m.young * ra, m.young * rb, ma * mb / (ma + mb), m);
}

// Sphere-wall: the wall side uses the sphere's radius and the wall's modulus
// (linear), or is a plane of infinite radius (Hertz-Mindlin: R* = r); the
// damping mass is the sphere's own.
inline ContactConstants wall_constants(double r, double mass, const Material& m) {
  if (m.hertz_mindlin)
    return hertz_constants(compliance(m.young, m.poisson) + compliance(m.wall_young, m.wall_poisson),
                           shear_compliance(m.young, m.poisson) +
                               shear_compliance(m.wall_young, m.wall_poisson),
                           r, mass, m);
  return contact_constants(m.wall_young * r, m.young * r, mass, m);
}

// What every slot of a kind shares: k_t / k_n (T / K), and for Hertz-Mindlin
// the tangential dashpot over the normal one.
struct SlotRatios {
  double tangential = 0.0, tangential_damping = 0.0;
};
inline SlotRatios pair_ratios(const Material& m) {
  if (!m.hertz_mindlin) return {m.tangential_ratio, 0.0};
  const double e = 2.0 * compliance(m.young, m.poisson), g = 2.0 * shear_compliance(m.young, m.poisson);
  return {6.0 * e / g, hertz_tangential_damping_ratio(e, g)};
}
inline SlotRatios wall_ratios(const Material& m) {
  if (!m.hertz_mindlin) return {m.tangential_ratio, 0.0};
  const double e = compliance(m.young, m.poisson) + compliance(m.wall_young, m.wall_poisson);
  const double g = shear_compliance(m.young, m.poisson) + shear_compliance(m.wall_young, m.wall_poisson);
  return {6.0 * e / g, hertz_tangential_damping_ratio(e, g)};
}

}  // namespace vt
