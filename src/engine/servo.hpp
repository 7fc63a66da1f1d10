// Wall motion: the stress servo (docs/model.md section 4) and the imposed axial strain rate.
#pragma once

#include <cstdint>

#include "engine/walls.hpp"

namespace vt {

struct ServoParams {
  double stress_damping = 0.25;   // weight 1 - stress_damping on the new correction
  double memory = 0.8;            // weight on the previous translation
  double max_velocity = 1.0;      // m/s, this stage's (the protocol sets it)
  bool count_dashpots = true;
  // Yade's TriaxialStressController: the limit on the raw correction, per
  // axis, and none on the filtered motion (servo.limit = "before_filter").
  bool limit_before_filter = false;
  // Steps between refreshes of the wall stiffness and damping the servo
  // reads (Yade's stiffnessUpdateInterval; Yade refreshes them at every step
  // of the first 100 too): 1, every step.
  std::int64_t stiffness_interval = 1;
  // The strain-controlled walls by Yade's forward-Euler rule (strain_step).
  bool yade_strain_rule = false;
  bool refreshes_stiffness(std::int64_t step) const {
    return stiffness_interval <= 1 || step < 100 || step % stiffness_interval == 0;
  }
};

// Moves a stress-controlled wall one step. The raw correction divides the
// force error by the effective stiffness K_w + C_w / dt: moving the wall by
// delta this step changes both the spring forces (K_w delta) and the dashpot
// forces (C_w delta / dt) of its contacts, and leaving the dashpots out is
// what makes Yade's rule overshoot into chatter on this material.
//
// Ours (after the filter): delta is limited to max_velocity dt and so is
// the filtered translation; a wall without contacts advances at the limit.
// Yade's (before the filter): delta alone is limited, to `axis_limit` dt,
// and a wall without contacts takes delta = that limit towards its target;
// the filter then drives the motion up to 0.75 / (1 - 0.8) = 3.75 times the
// limit, and the wall moves by its velocity times dt, as Yade's
// NewtonIntegrator moves it.
void servo_step(Wall& wall, int wall_index, double target_force, double axis_limit,
                const ServoParams& params, double dt);

// Yade's velocity limit of the walls of `axis`: max_velocity scaled by the
// axis's share of the cell's size, 3 l_k / (l_x + l_y + l_z) (1 in a cube),
// in Yade's order of operations.
double yade_axis_limit(const Cell& cell, int axis, double max_velocity);

// Moves the two walls of `axis` symmetrically so that the cell length changes
// by the factor exp(-strain_increment) over the step (strain_increment is the
// integral of the compression-positive strain rate over the step), or with
// `yade_rule` by 1 - strain_increment (Yade's walls move at half the rate
// times the length). With lag > 0 the length rate relaxes towards that
// target as in Yade (v += (v_target - v)(1 - lag)); lag = 0 follows it exactly.
void strain_step(Cell& cell, int axis, double strain_increment, double lag, double dt,
                 bool yade_rule = false);

}  // namespace vt
