// The periodic cell's boundary (docs/model.md section 8): an orthogonal box
// H = diag(L_x, L_y, L_z) deforming with a velocity gradient L = diag(L_xx,
// L_yy, L_zz), H(t + dt) = (1 + dt L) H(t). Its six faces are the Cell's
// "walls" (walls.hpp): each axis stress- or strain-controlled as the walls
// are, so the protocol drives both boundaries alike.
//
// The spheres' stored velocities are their fluctuations about the affine
// field L (x - centre); the integrator carries every centre with that field
// as the faces are carried, so a packing without fluctuations deforms
// exactly affinely, and Cundall's damping and the kinetic stress read the
// fluctuations directly. (Yade stores the total velocity and adds the
// change of L x to it when L changes, homoDeform = 2; the two differ by
// terms of order (strain rate)^2 dt, and a Yade lattice drifts off the
// affine field by its strain squared over a constant L.)
#pragma once

#include <array>
#include <cstdint>

#include "engine/contact_kernel.hpp"
#include "engine/energy_ledger.hpp"
#include "engine/servo.hpp"
#include "engine/walls.hpp"

namespace vt {

// What the pair loop reads of the box this step: its lengths, the rate of
// its last step's motion, and the dashpots' weight in the stiffness.
PeriodicImages periodic_images(const Cell& cell, const ServoParams& servo, double dt);

// The strain-controlled axes' L_kk over the coming step, from its imposed
// compression-positive strain increment: the length exactly exp(-strain)
// times, or 1 - strain (Yade's rule), with Yade's optional first-order lag
// on the rate (as strain_step moves walls); a held (Fixed) axis's is 0.
// Before the step.
void set_strain_rates(Cell& cell, const std::array<double, 3>& strain_increment, double lag,
                      double dt, bool yade_rule);

// From the step's pair block sums (StepDissipation::pair_stress): each
// face's normal force, the contact stress sum f_k d_k / V times its area
// (what crosses it); with `stiffness` its affine stiffness, that of the
// stress against a strain of the axis moving both faces, 2 sum (k_n n_k^4 +
// k_t n_k^2 (1 - n_k^2)) |d|^2 / L_k^2 (N/m, a wall's units), with the
// dashpots' 2 sum c_n n_k^4 |d|^2 / L_k^2 / dt in it when the servo counts
// them (the face's damping is then 0: summed once, not twice).
void measure_contact_stress(Cell& cell, const StepDissipation& sums, bool stiffness);

// The kinetic stress sum m u_k^2 / V from the step's particle block sums
// (StepDissipation::kinetic), after the integration.
void measure_kinetic_stress(Cell& cell, const StepDissipation& sums);

// The servo: the stress-controlled axes' L_kk of this step, from the total
// stress now (the contact stress of this step's forces and the last step's
// kinetic stress), before the spheres move. Each face's servo translation
// (servo_step, by the face's affine stiffness), capped at `face_limit` m/s
// and at max_strain_rate L_k / 2 (if positive), gives L_kk = (T_low +
// T_high) / (L_k dt). A held axis's L_kk is 0.
void steer_stress_axes(Cell& cell, const std::array<double, 3>& target_stress,
                       const std::array<double, 3>& face_limit, double max_strain_rate,
                       const ServoParams& servo, double dt);

// After the step: the faces move with the step's affine field, as the
// integrator moved the centres.
void move_periodic_faces(Cell& cell, double dt);

}  // namespace vt
