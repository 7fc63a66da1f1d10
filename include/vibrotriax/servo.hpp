// Wall motion: the stress servo (SPEC 4) and the imposed axial strain rate.
#pragma once

#include "vibrotriax/walls.hpp"

namespace vt {

struct ServoParams {
  double stress_damping = 0.25;   // weight 1 - stress_damping on the new correction
  double memory = 0.8;            // weight on the previous translation
  double max_velocity = 1.0;      // m/s, applied to the filtered motion
  bool count_dashpots = true;
};

// Moves a stress-controlled wall one step. The raw correction divides the
// force error by the effective stiffness K_w + C_w / dt: moving the wall by
// delta this step changes both the spring forces (K_w delta) and the dashpot
// forces (C_w delta / dt) of its contacts, and leaving the dashpots out is
// what makes Yade's rule overshoot into chatter on this material. A wall
// without contacts advances at the velocity limit.
void servo_step(Wall& wall, int wall_index, double target_force, const ServoParams& params,
                double dt);

// Moves the two walls of `axis` symmetrically so that the cell length changes
// by the factor exp(-strain_increment) over the step (strain_increment is the
// integral of the compression-positive strain rate over the step). With
// lag > 0 the length rate relaxes towards that target as in Yade
// (v += (v_target - v)(1 - lag)); lag = 0 follows it exactly.
void strain_step(Cell& cell, int axis, double strain_increment, double lag, double dt);

}  // namespace vt
