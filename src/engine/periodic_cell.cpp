#include "engine/periodic_cell.hpp"

#include <algorithm>
#include <cmath>

namespace vt {

PeriodicImages periodic_images(const Cell& cell, const ServoParams& servo, double dt) {
  PeriodicImages images;
  images.dashpot_weight = servo.count_dashpots ? 1.0 / dt : 0.0;
  for (int axis = 0; axis < 3; ++axis) {
    const auto k = static_cast<std::size_t>(axis);
    images.length[k] = cell.length(axis);
    // The rate of the last step's motion, as the faces made it: (H(t) -
    // H(t - dt)) / (dt H(t)) times a branch is exactly what the affine field
    // changed it by over that step, which the contacts pair with the
    // spheres' own half-step velocities (leapfrog's lag, as a wall's
    // velocity is its last step's).
    images.rate[k] = cell.strain_rate(axis);
  }
  return images;
}

void set_strain_rates(Cell& cell, const std::array<double, 3>& strain_increment, double lag,
                      double dt, bool yade_rule) {
  for (int axis = 0; axis < 3; ++axis) {
    const auto k = static_cast<std::size_t>(axis);
    const WallMode mode = cell.walls[Cell::low_wall(axis)].mode;
    // A held axis stops at once, as a wall does.
    if (mode == WallMode::Fixed) cell.velocity_gradient[k] = 0.0;
    if (mode != WallMode::StrainRate) continue;
    const double target =
        (yade_rule ? -strain_increment[k] : std::expm1(-strain_increment[k])) / dt;
    double& rate = cell.velocity_gradient[k];
    rate = lag > 0.0 ? rate + (target - rate) * (1.0 - lag) : target;
  }
}

void measure_contact_stress(Cell& cell, const StepDissipation& sums, bool stiffness) {
  // In block order, so the sums do not depend on the thread count.
  std::array<double, kStressSums> total{};
  for (std::size_t b = 0; b < sums.pair_stress.size(); b += kStressSums)
    for (std::size_t q = 0; q < kStressSums; ++q) total[q] += sums.pair_stress[b + q];
  for (int axis = 0; axis < 3; ++axis) {
    const auto k = static_cast<std::size_t>(axis);
    const double length = cell.length(axis);
    for (const std::size_t w : {Cell::low_wall(axis), Cell::high_wall(axis)}) {
      Wall& face = cell.walls[w];
      face.normal_force = total[k] / length;  // sigma_c V / L = sigma_c times the area
      if (!stiffness) continue;
      face.stiffness = 2.0 * total[3 + k] / (length * length);
      face.damping = 0.0;  // in the stiffness already, divided by dt
    }
  }
}

void measure_kinetic_stress(Cell& cell, const StepDissipation& sums) {
  std::array<double, 3> kinetic{};
  for (std::size_t b = 0; b < sums.kinetic.size(); b += 3)
    for (std::size_t q = 0; q < 3; ++q) kinetic[q] += sums.kinetic[b + q];
  const double volume = cell.volume();
  for (std::size_t k = 0; k < 3; ++k) cell.kinetic_stress[k] = kinetic[k] / volume;
}

void steer_stress_axes(Cell& cell, const std::array<double, 3>& target_stress,
                       const std::array<double, 3>& face_limit, double max_strain_rate,
                       const ServoParams& servo, double dt) {
  for (int axis = 0; axis < 3; ++axis) {
    const auto k = static_cast<std::size_t>(axis);
    if (cell.walls[Cell::low_wall(axis)].mode != WallMode::Stress) continue;
    const double length = cell.length(axis);
    double limit = face_limit[k];
    if (max_strain_rate > 0.0) limit = std::min(limit, 0.5 * max_strain_rate * length);
    // The force the servo weighs: the total stress (with its kinetic part)
    // over the face.
    const double force = cell.stress(axis) * cell.area(axis);
    double translations = 0.0;  // both faces', outward
    for (const std::size_t w : {Cell::low_wall(axis), Cell::high_wall(axis)}) {
      Wall trial = cell.walls[w];
      trial.normal_force = force;
      servo_step(trial, static_cast<int>(w), target_stress[k] * cell.area(axis), limit, servo, dt);
      cell.walls[w].translation = trial.translation;
      translations += trial.translation;
    }
    cell.velocity_gradient[k] = translations / (length * dt);
  }
}

void move_periodic_faces(Cell& cell, double dt) {
  for (int axis = 0; axis < 3; ++axis) {
    // The integrator's own arithmetic: a face is where a centre on it went.
    const double stretch = dt * cell.velocity_gradient[static_cast<std::size_t>(axis)];
    const double centre = cell.centre(axis);
    for (const std::size_t w : {Cell::low_wall(axis), Cell::high_wall(axis)}) {
      Wall& face = cell.walls[w];
      const double before = face.position;
      face.position = before + stretch * (before - centre);
      face.velocity = (face.position - before) / dt;
    }
  }
}

}  // namespace vt
