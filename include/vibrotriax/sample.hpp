// The sample of a config: its spheres in the initial cubic cell, and the
// simulation parameters that every run and every benchmark workload takes
// from a config, in one place so that `run` and `bench` cannot drift apart.
#pragma once

#include "vibrotriax/config.hpp"
#include "vibrotriax/simulation.hpp"

namespace vt {

// The contact material of a config's spheres and walls.
Material material_of(const Config& config);

// Sets the material, the servo, dt = f dt_cr, the local damping, the wall
// friction and the neighbour list's skin from `config` and the spheres
// already in `sim`. Not the sphere friction: the protocol sets it for each
// stage (and a benchmark for its workload).
void apply_config(const Config& config, Simulation& sim);

// The spheres of the random cloud or of the CSV file in the initial cube of
// stress-controlled walls, with apply_config. A sample that cannot be built
// is bad input: ConfigError naming the key.
Simulation build_simulation(const Config& config);

}  // namespace vt
