// Macroscopic quantities of the specimen: stresses, strains, friction angle,
// unbalanced force, coordination number, porosity, kinetic energy.
#pragma once

#include <array>

#include "engine/simulation.hpp"

namespace vt {

struct Macroscopic {
  std::array<double, 3> stress{};   // Pa, compression positive
  std::array<double, 3> strain{};   // ln(l / L)
  double volumetric_strain = 0.0;
  double deviatoric_stress = 0.0;   // q = sigma_z - P
  double mean_stress = 0.0;         // p = (sigma_x + sigma_y + sigma_z) / 3
  double friction_angle = 0.0;      // rad, asin((sigma_z - P) / (sigma_z + P))
  double unbalanced_force = 0.0;
  double coordination_number = 0.0; // 2 (sphere-sphere contacts) / N
  double porosity = 0.0;
  double kinetic_energy = 0.0;      // J, translation and rotation
};

// Yade's unbalancedForce: mean resultant force on the particles over the
// mean contact force (sphere-sphere and sphere-wall contacts). Serial, in
// storage order, so it does not depend on the thread count.
double unbalanced_force(const Simulation& sim);

double friction_angle(double sigma_axial, double confining);

// Translational and rotational kinetic energy, J.
double kinetic_energy(const Particles& p);

Macroscopic measure(const Simulation& sim, const std::array<double, 3>& reference_length,
                    double confining_pressure);

}  // namespace vt
