// The energy ledger's balance at a row: the cumulative terms the engine
// keeps (engine/energy_ledger.hpp) beside the kinetic and elastic energies,
// which are functions of the state, and the closure error of the sum.
#pragma once

#include "engine/energy_ledger.hpp"
#include "engine/simulation.hpp"

namespace vt {

// The elastic energy stored in the contacts, sum of k_n u_n^2 / 2 (the
// spring part of F_n) and |F_t|^2 / (2 k_t), pairs and walls.
double elastic_energy(const Simulation& sim);

// The ledger with the state functions, at a sample.
struct EnergyBalance {
  EnergyLedger ledger;
  double kinetic = 0.0, elastic = 0.0;  // J, now
  double initial = 0.0;                 // J, E_0: kinetic + elastic at the start

  // (W - (E_kin + E_el - E_0) - D_visc - D_fric - D_damp) / W; 0 before any work.
  double closure_error() const;
};

}  // namespace vt
