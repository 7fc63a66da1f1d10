#include "run/detail/observation.hpp"

#include <numbers>

namespace vt {

Observation observe(const Simulation& sim, const ProtocolState& state, const Config& config,
                    double initial_energy) {
  Observation o;
  o.t = static_cast<double>(sim.step) * sim.dt;
  o.step = sim.step;
  o.stage = state.stage;
  o.macro = measure(sim, state.reference_length, config.compaction.pressure);
  o.network = analyze_network(sim, sim.friction);
  o.field = measure_field_variables(sim, config.compaction.pressure, o.macro.mean_stress);
  o.energy = {sim.energy, o.macro.kinetic_energy, elastic_energy(sim), initial_energy};
  return o;
}

std::vector<SeriesColumn> series_columns(const TableLayout& layout) {
  std::vector<SeriesColumn> columns{
      {"t", "s", "simulated time since the start of the run", false},
      {"step", "1", "time step index", true},
      {"phase", "1", layout.rest ? "1 compaction, 2 shear, 3 vibration, 4 rest"
                                 : "1 compaction, 2 shear, 3 vibration", true},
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
      {"mechanical_coordination_number", "1",
       "(2 C - N_1) / (N - N_0 - N_1): contacts per sphere without the rattlers", false},
      {"rattler_fraction", "1", "spheres with fewer than 2 contacts (walls counted) / N", false},
      {"sliding_fraction", "1", "touching pairs at the Coulomb limit / touching pairs", false},
      {"sliding_fraction_strong", "1",
       "the same among the strong pairs (F_n above the mean)", false},
      {"fabric_anisotropy", "1", "sqrt(2/3 a_ij a_ij) of the contact normals' fabric", false},
      {"fabric_anisotropy_strong", "1", "the same, strong pairs", false},
      {"fabric_anisotropy_weak", "1", "the same, weak pairs", false},
      {"force_fabric_anisotropy", "1",
       "the same with n n weighted by F_n / mean F_n", false},
      {"force_fabric_anisotropy_strong", "1", "the same, strong pairs", false},
      {"force_fabric_anisotropy_weak", "1", "the same, weak pairs", false},
      {"fabric_zz", "1", "F_zz of the contact normals' fabric (1/3 when isotropic)", false},
      {"fabric_zz_strong", "1", "the same, strong pairs", false},
      {"fabric_zz_weak", "1", "the same, weak pairs", false},
      {"work_boundary", "J", "work of the walls on the spheres since the start", false},
      {"energy_kinetic", "J", "kinetic energy, translation and rotation", false},
      {"energy_elastic", "J", "k_n u_n^2 / 2 + |F_t|^2 / (2 k_t) over the contacts", false},
      {"dissipated_viscous", "J", "normal dashpots, since the start", false},
      {"dissipated_friction", "J", "Coulomb sliders, since the start", false},
      {"dissipated_damping", "J", "local (Cundall) damping, since the start", false},
      {"energy_closure_error", "1",
       "(W - (E_kin + E_el - E_0) - D_visc - D_fric - D_damp) / W", false},
  };
  if (layout.periodic) {
    // After sigma_z: a periodic cell's sigma_* is Love-Weber's contact
    // stress plus this kinetic part.
    const auto after_sigma_z = columns.begin() + 6;
    columns.insert(after_sigma_z,
                   {{"sigma_x_kinetic", "Pa", "periodic cell: the kinetic part sum m u_x^2 / V of sigma_x", false},
                    {"sigma_y_kinetic", "Pa", "periodic cell: the kinetic part of sigma_y", false},
                    {"sigma_z_kinetic", "Pa", "periodic cell: the kinetic part of sigma_z", false}});
  }
  if (layout.rolling) {
    columns.back().description = "(W - (E_kin + E_el - E_0) - D_visc - D_fric - D_damp - D_roll) / W";
    columns.insert(columns.end() - 1, {"dissipated_rolling", "J",
                                       "rolling resistance (its cap and dashpot), since the start",
                                       false});
  }
  if (layout.field)
    columns.insert(
        columns.end(),
        {{"granular_temperature", "1",
          "rho <|v - v_affine|^2> / P: the spheres' agitation about the cell's affine motion",
          false},
         {"inertial_number", "1",
          "the cell's equivalent strain rate x mean diameter / sqrt(p / rho)", false},
         {"contact_strain", "1", "mean overlap / (r_a + r_b) of the touching pairs", false}});
  return columns;
}

std::vector<double> series_row(const Simulation& sim, const Observation& o,
                               const TableLayout& layout) {
  const Macroscopic& d = o.macro;
  std::vector<double> row{o.t, static_cast<double>(o.step),
                          static_cast<double>(static_cast<int>(o.stage)),
                          d.stress[0], d.stress[1], d.stress[2]};
  if (layout.periodic)
    for (const double kinetic : sim.cell.kinetic_stress) row.push_back(kinetic);
  for (const double value : {d.strain[0], d.strain[1], d.strain[2], d.volumetric_strain,
                          d.deviatoric_stress, d.mean_stress,
                          d.friction_angle * 180.0 / std::numbers::pi,
                          d.unbalanced_force, d.coordination_number, d.porosity,
                          d.kinetic_energy})
    row.push_back(value);
  for (const Wall& w : sim.cell.walls) row.push_back(w.position);
  for (const auto& [name, value] : network_values(o.network)) row.push_back(value);
  const EnergyBalance& e = o.energy;
  for (const double value : {e.ledger.work_boundary, e.kinetic, e.elastic,
                             e.ledger.dissipated_viscous, e.ledger.dissipated_friction,
                             e.ledger.dissipated_damping})
    row.push_back(value);
  if (layout.rolling) row.push_back(e.ledger.dissipated_rolling);
  row.push_back(e.closure_error());
  if (layout.field)
    for (const auto& [name, value] : field_values(o.field)) row.push_back(value);
  return row;
}

std::vector<SeriesColumn> period_columns(const TableLayout& layout) {
  std::vector<SeriesColumn> columns{
      {"period", "1", "vibration period, 0 for the first", true},
      {"t_start", "s", "time at the start of the period", false},
      {"sigma_z_mean", "Pa", "mean axial stress over the period", false},
      {"sigma_z_amplitude", "Pa", "amplitude of the axial stress's first harmonic at f_v", false},
      {"eps_z_amplitude", "1",
       "amplitude of the compressive axial strain's first harmonic at f_v", false},
      {"phase_lag_deg", "deg", "loss angle: the strain's lag behind the stress", false},
      {"dynamic_modulus", "Pa", "stress amplitude / strain amplitude", false},
      {"loss_factor", "1", "tan of the loss angle", false},
      {"eps_z_mean", "1", "mean axial strain over the period (its drift: the permanent strain)", false},
      {"eps_v_mean", "1", "mean volumetric strain over the period", false},
      {"sliding_fraction_mean", "1", "mean sliding fraction over the period", false},
      {"fabric_anisotropy_mean", "1", "mean fabric anisotropy over the period", false},
      {"samples", "1", "samples in the period", true},
  };
  if (layout.field)
    columns.insert(columns.end(),
                   {{"granular_temperature_mean", "1", "mean granular temperature over the period",
                     false},
                    {"inertial_number_mean", "1", "mean inertial number over the period", false}});
  return columns;
}

std::vector<double> period_row(const PeriodResponse& r, const TableLayout& layout) {
  std::vector<double> row{static_cast<double>(r.period), r.t_start, r.sigma_z_mean,
                          r.sigma_z_amplitude, r.eps_z_amplitude, r.phase_lag_deg,
                          r.dynamic_modulus, r.loss_factor, r.eps_z_mean, r.eps_v_mean,
                          r.sliding_fraction_mean, r.fabric_anisotropy_mean,
                          static_cast<double>(r.samples)};
  if (layout.field) {
    row.push_back(r.granular_temperature_mean);
    row.push_back(r.inertial_number_mean);
  }
  return row;
}

std::vector<std::pair<std::string, double>> network_values(const Network& n) {
  return {{"mechanical_coordination_number", n.mechanical_coordination},
          {"rattler_fraction", n.rattler_fraction},
          {"sliding_fraction", n.sliding_fraction},
          {"sliding_fraction_strong", n.sliding_fraction_strong},
          {"fabric_anisotropy", n.contacts.anisotropy},
          {"fabric_anisotropy_strong", n.contacts_strong.anisotropy},
          {"fabric_anisotropy_weak", n.contacts_weak.anisotropy},
          {"force_fabric_anisotropy", n.forces.anisotropy},
          {"force_fabric_anisotropy_strong", n.forces_strong.anisotropy},
          {"force_fabric_anisotropy_weak", n.forces_weak.anisotropy},
          {"fabric_zz", n.contacts.zz},
          {"fabric_zz_strong", n.contacts_strong.zz},
          {"fabric_zz_weak", n.contacts_weak.zz}};
}

std::vector<std::pair<std::string, double>> field_values(const FieldVariables& f) {
  return {{"granular_temperature", f.granular_temperature},
          {"inertial_number", f.inertial_number},
          {"contact_strain", f.contact_strain}};
}

}  // namespace vt
