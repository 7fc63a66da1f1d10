#include "engine/servo.hpp"

#include <algorithm>
#include <cmath>

namespace vt {

void servo_step(Wall& wall, int wall_index, double target_force, double axis_limit,
                const ServoParams& params, double dt) {
  const double limit = axis_limit * dt;
  const double stiffness = wall.stiffness + (params.count_dashpots ? wall.damping / dt : 0.0);
  const double outward = -Cell::inward_sign(wall_index);
  // Positive error: too much force, move outward.
  const double error = wall.normal_force - target_force;
  if (params.limit_before_filter) {
    double delta = 0.0;
    if (error != 0.0)
      delta = stiffness != 0.0 ? std::copysign(std::min(std::abs(error / stiffness), limit), error)
                               : std::copysign(limit, error);
    const double translation = (1.0 - params.stress_damping) * delta + params.memory * wall.translation;
    wall.translation = translation;
    wall.velocity = outward * translation / dt;
    wall.position += wall.velocity * dt;
    return;
  }
  const double delta = stiffness > 0.0 ? std::clamp(error / stiffness, -limit, limit)
                                       : (target_force > 0.0 ? -limit : 0.0);
  const double translation = std::clamp(
      (1.0 - params.stress_damping) * delta + params.memory * wall.translation, -limit, limit);
  wall.translation = translation;
  wall.position += outward * translation;
  wall.velocity = outward * translation / dt;
}

double yade_axis_limit(const Cell& cell, int axis, double max_velocity) {
  const double sum = (cell.length(1) + cell.length(0)) + cell.length(2);
  return 3.0 * cell.length(axis) / sum * max_velocity;
}

void strain_step(Cell& cell, int axis, double strain_increment, double lag, double dt,
                 bool yade_rule) {
  Wall& lo = cell.walls[Cell::low_wall(axis)];
  Wall& hi = cell.walls[Cell::high_wall(axis)];
  const double length = hi.position - lo.position;
  // The exact length change, or Yade's first-order one.
  const double target =
      yade_rule ? -(length * strain_increment) : length * std::expm1(-strain_increment);
  const double previous = (hi.velocity - lo.velocity) * dt;
  const double change = lag > 0.0 ? previous + (target - previous) * (1.0 - lag) : target;
  lo.position -= 0.5 * change;
  hi.position += 0.5 * change;
  lo.velocity = -0.5 * change / dt;
  hi.velocity = 0.5 * change / dt;
}

}  // namespace vt
