// The variables the field uses to say what shaking does to a packing: the
// granular temperature (the agitation about the cell's affine motion), the
// inertial number (how fast the cell deforms against its confinement) and
// the contact strain (how far the contacts are squeezed, which a vibration
// must undo to open them). docs/model.md section 7.7.
#pragma once

#include "engine/simulation.hpp"

namespace vt {

struct FieldVariables {
  double granular_temperature = 0.0;  // rho <|v - v_affine|^2> / P
  double inertial_number = 0.0;       // eps_dot_eq d_mean / sqrt(p / rho)
  double contact_strain = 0.0;        // mean over touching pairs of overlap / (r_a + r_b)
};

// `confining_pressure` scales the temperature (P), `mean_stress` (p, the
// measured one) the inertial number. Serial, in storage order.
FieldVariables measure_field_variables(const Simulation& sim, double confining_pressure,
                                       double mean_stress);

}  // namespace vt
