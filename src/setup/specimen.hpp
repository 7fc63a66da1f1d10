// The specimen of a config: its spheres in the initial cubic cell, and the
// simulation parameters that every run and every benchmark workload takes
// from a config, in one place so that `run` and `bench` cannot drift apart.
#pragma once

#include <vector>

#include "config/config.hpp"
#include "engine/simulation.hpp"

namespace vt {

// The solid fraction of the reference's initial cloud: 1200 spheres of 1 cm
// in a cube of 0.3 m (docs/model.md section 7: `cell.size = "auto"` keeps it for any specimen).
inline constexpr double kReferenceCloudFraction =
    1200.0 * (4.0 / 3.0 * 3.14159265358979323846 * 0.01 * 0.01 * 0.01) / (0.3 * 0.3 * 0.3);

// The side of the cube that holds spheres of `solid_volume` (m^3) at the
// reference's initial solid fraction.
double auto_cell_size(double solid_volume);

// The shear's compression-positive axial strain rate, from the inertial
// number I = eps_dot (2 r) / sqrt(P / rho) with spheres of radius r.
double shear_strain_rate(const Config& config, double radius);

// The r of the inertial number: particles.radius for "mono" spheres (also
// from an initial_file), else half the D50 (by mass) of the spheres made.
double inertial_radius(const Config& config, const Particles& particles);

// The contact material of a config's spheres and walls.
Material material_of(const Config& config);

// Sets the material, the servo, dt = f dt_cr, the local damping, the wall
// friction and the neighbour list's skin from `config` and the spheres
// already in `sim`. Not the sphere friction: the protocol sets it for each
// stage (and a benchmark for its workload).
void apply_config(const Config& config, Simulation& sim);

// The radii of a config's random cloud, largest first: `count` copies of
// particles.radius for "mono", else drawn by mass from the size
// distribution, from its own stream of random.seed.
std::vector<double> cloud_radii(const Config& config);

// The spheres of the random cloud or of the CSV file in the initial cube of
// stress-controlled walls (of side cell.size, or the automatic one), with
// apply_config. A specimen that cannot be built is bad input: ConfigError
// naming the key.
Simulation build_simulation(const Config& config);

}  // namespace vt
