#include "vibrotriax/series_record.hpp"

#include <numbers>

namespace vt {

std::vector<SeriesColumn> series_columns() {
  return {
      {"t", "s", "simulated time since the start of the run", false},
      {"step", "1", "time step index", true},
      {"phase", "1", "1 compaction, 2 shear, 3 vibration", true},
      {"sigma_x", "Pa", "stress on the x walls, compression positive", false},
      {"sigma_y", "Pa", "stress on the y walls, compression positive", false},
      {"sigma_z", "Pa", "axial stress on the z walls, compression positive", false},
      {"eps_x", "1", "logarithmic strain ln(l_x / L_x), L from the end of compaction", false},
      {"eps_y", "1", "logarithmic strain ln(l_y / L_y)", false},
      {"eps_z", "1", "axial logarithmic strain ln(l_z / L_z), negative in compression", false},
      {"eps_v", "1", "volumetric strain eps_x + eps_y + eps_z", false},
      {"q", "Pa", "deviatoric stress sigma_z - P", false},
      {"p", "Pa", "mean stress (sigma_x + sigma_y + sigma_z) / 3", false},
      {"phi", "deg",
       "mobilised friction angle asin((sigma_z - P) / (sigma_z + P)); NaN while sigma_z < 0",
       false},
      {"unbalanced_force", "1", "mean resultant particle force over mean contact force", false},
      {"coordination_number", "1", "2 x sphere-sphere contacts / particles", false},
      {"porosity", "1", "1 - solid volume / cell volume", false},
      {"kinetic_energy", "J", "translational and rotational kinetic energy", false},
      {"wall_x_low", "m", "position of the low x wall", false},
      {"wall_x_high", "m", "position of the high x wall", false},
      {"wall_y_low", "m", "position of the low y wall", false},
      {"wall_y_high", "m", "position of the high y wall", false},
      {"wall_z_low", "m", "position of the low z wall", false},
      {"wall_z_high", "m", "position of the high z wall", false},
  };
}

std::vector<double> series_row(const Simulation& sim, Phase phase, const Diagnostics& d) {
  std::vector<double> row{static_cast<double>(sim.step) * sim.dt,
                          static_cast<double>(sim.step),
                          static_cast<double>(static_cast<int>(phase)),
                          d.stress[0], d.stress[1], d.stress[2],
                          d.strain[0], d.strain[1], d.strain[2], d.volumetric_strain,
                          d.deviatoric_stress, d.mean_stress,
                          d.friction_angle * 180.0 / std::numbers::pi,
                          d.unbalanced_force, d.coordination_number, d.porosity,
                          d.kinetic_energy};
  for (const Wall& w : sim.cell.walls) row.push_back(w.position);
  return row;
}

}  // namespace vt
