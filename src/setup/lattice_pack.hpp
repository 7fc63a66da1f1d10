// A synthetic benchmark specimen: a simple-cubic pack of equal spheres, each in
// contact with its six lattice neighbours (or the wall in their place), so the
// cost per particle-step can be measured at any N without a compaction.
#pragma once

#include <cstdint>

#include "config/config.hpp"
#include "engine/simulation.hpp"

namespace vt {

// Overlap of two lattice neighbours, m: small against the skin (0.2 r), so
// the contacts stay closed and the neighbour lists are built only once.
inline constexpr double lattice_pair_overlap = 4e-6;
// Magnitude of the random initial velocity components, m/s: enough for the
// contacts to do real work (tangential forces, spins), not a static lattice.
inline constexpr double lattice_velocity = 1e-4;

// Overlap of an outer sphere with its wall, m: the one at which the wall
// contact pushes as hard as the pair contact on the sphere's other side,
// lattice_pair_overlap x k_n(pair) / k_n(wall) by the linear normal law, so
// every sphere starts in equilibrium (net force zero, walls included).
// Equal to the pair overlap when the walls have the particles' modulus (the
// default): k_n = E r for both (contact_law.hpp). Not half of it, as the
// geometric mirror image would have it: the wall is not a rigid mirror but
// has a spring of its own in series with the sphere's.
double lattice_wall_overlap(const Config& config = {});

// n in [1, 2^10] whose cube n^3 is nearest to `particles`.
int lattice_side_for(std::int64_t particles);

// per_side^3 spheres of config.particles.radius at spacing 2 r - pair
// overlap, inside six Fixed walls at lattice_wall_overlap(config), with the
// parameters of apply_config (specimen.hpp) and the friction of the shear,
// particles.friction.
// Velocities are uniform in [-lattice_velocity, lattice_velocity] per
// component from config.random.seed; spins start at zero. Particle i, j, k
// (x fastest) has storage index and id i + n (j + n k).
Simulation lattice_pack(int per_side, const Config& config = {});

}  // namespace vt
