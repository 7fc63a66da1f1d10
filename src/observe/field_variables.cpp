#include "observe/field_variables.hpp"

#include <array>
#include <cmath>

namespace vt {

FieldVariables measure_field_variables(const Simulation& sim, double confining_pressure,
                                       double mean_stress) {
  const Particles& p = sim.particles;
  const Cell& cell = sim.cell;
  const std::array<double, 3> rate = {cell.strain_rate(0), cell.strain_rate(1),
                                      cell.strain_rate(2)};
  FieldVariables f;
  // The affine field interpolates the two walls of each axis; a periodic
  // cell stores the fluctuations themselves (docs/model.md section 8).
  std::array<double, 3> low_velocity{}, low{};
  if (!cell.periodic)
    for (int axis = 0; axis < 3; ++axis) {
      low_velocity[static_cast<std::size_t>(axis)] = cell.walls[Cell::low_wall(axis)].velocity;
      low[static_cast<std::size_t>(axis)] = cell.low(axis);
    }
  double squares = 0.0;
  for (std::size_t i = 0; i < p.size(); ++i) {
    const double position[3] = {p.x[i], p.y[i], p.z[i]};
    const double velocity[3] = {p.vx[i], p.vy[i], p.vz[i]};
    for (std::size_t k = 0; k < 3; ++k) {
      const double fluctuation =
          cell.periodic ? velocity[k]
                        : velocity[k] - (low_velocity[k] + rate[k] * (position[k] - low[k]));
      squares += fluctuation * fluctuation;
    }
  }
  const double n = static_cast<double>(p.size());
  if (p.size() == 0) return f;
  f.granular_temperature = p.density * (squares / n) / confining_pressure;

  // The von Mises equivalent rate sqrt(2/3 e':e'), which in an isochoric
  // triaxial shear is |eps_dot_z|: the rate shear.inertial_number names.
  const double trace = (rate[0] + rate[1] + rate[2]) / 3.0;
  double deviator = 0.0;
  for (const double r : rate) deviator += (r - trace) * (r - trace);
  const double equivalent = std::sqrt(2.0 / 3.0 * deviator);
  f.inertial_number =
      mean_stress > 0.0 ? equivalent * mean_diameter(p) / std::sqrt(mean_stress / p.density) : NAN;

  const PairContacts& pc = sim.pairs;
  double strain = 0.0;
  std::size_t touching = 0;
  for (std::size_t c = 0; c < pc.size(); ++c)
    if (pc.overlap[c] > 0.0) {
      strain += pc.overlap[c] / (p.radius[static_cast<std::size_t>(pc.a[c])] +
                                 p.radius[static_cast<std::size_t>(pc.b[c])]);
      ++touching;
    }
  f.contact_strain = touching > 0 ? strain / static_cast<double>(touching) : 0.0;
  return f;
}

}  // namespace vt
