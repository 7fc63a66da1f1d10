#include "vibrotriax/servo.hpp"

#include <algorithm>
#include <cmath>

namespace vt {

void servo_step(Wall& wall, int wall_index, double target_force, const ServoParams& params,
                double dt) {
  const double limit = params.max_velocity * dt;
  const double stiffness = wall.stiffness + (params.count_dashpots ? wall.damping / dt : 0.0);
  // Positive delta: too much force, move outward.
  const double delta = stiffness > 0.0
                           ? std::clamp((wall.normal_force - target_force) / stiffness, -limit, limit)
                           : (target_force > 0.0 ? -limit : 0.0);
  const double translation = std::clamp(
      (1.0 - params.stress_damping) * delta + params.memory * wall.translation, -limit, limit);
  const double outward = -Cell::inward_sign(wall_index);
  wall.translation = translation;
  wall.position += outward * translation;
  wall.velocity = outward * translation / dt;
}

void strain_step(Cell& cell, int axis, double strain_increment, double lag, double dt) {
  Wall& lo = cell.walls[Cell::low_wall(axis)];
  Wall& hi = cell.walls[Cell::high_wall(axis)];
  const double length = hi.position - lo.position;
  const double target = length * std::expm1(-strain_increment);  // exact length change
  const double previous = (hi.velocity - lo.velocity) * dt;
  const double change = lag > 0.0 ? previous + (target - previous) * (1.0 - lag) : target;
  lo.position -= 0.5 * change;
  hi.position += 0.5 * change;
  lo.velocity = -0.5 * change / dt;
  hi.velocity = 0.5 * change / dt;
}

}  // namespace vt
