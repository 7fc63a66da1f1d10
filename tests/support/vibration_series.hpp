// The vibration stage of a protocol run to its end, recorded step by step:
// each step's sigma_z at the time its forces were measured (the step's
// start), for the first harmonics the tests fit.
#pragma once

#include <vector>

#include "protocol/protocol.hpp"

namespace vt_test {

struct StressSeries {
  std::vector<double> t, sigma_z;
};

inline StressSeries vibration_sigma_z(vt::Protocol& protocol, const vt::Simulation& sim) {
  StressSeries s;
  while (!protocol.finished()) {
    protocol.advance();
    if (protocol.state.stage != vt::Stage::Vibration) continue;
    s.t.push_back(protocol.stage_time() - sim.dt);
    s.sigma_z.push_back(sim.cell.stress(2));
  }
  return s;
}

}  // namespace vt_test
