#include "vibrotriax/sweep.hpp"

#include <numbers>

#include <fmt/format.h>

namespace vt {

const char* sweep_variable_name(SweepVariable variable) {
  return variable == SweepVariable::Amplitude ? "amplitude" : "frequency";
}

double SweepCase::strain_amplitude() const {
  return amplitude / (2.0 * std::numbers::pi * frequency);
}

double SweepCase::acceleration_amplitude() const {
  return amplitude * 2.0 * std::numbers::pi * frequency;
}

std::string SweepCase::name() const {
  return fmt::format("case {} (seed {}, A_v = {:.4g} 1/s, f_v = {:.4g} Hz)", index, seed,
                     amplitude, frequency);
}

std::vector<SweepCase> Sweep::cases() const {
  std::vector<SweepCase> list;
  for (const std::int64_t seed : seeds)
    for (std::size_t v = 0; v < values.size(); ++v) {
      SweepCase c;
      c.index = static_cast<int>(list.size());
      c.seed = seed;
      c.value_index = static_cast<int>(v);
      if (vary == SweepVariable::Amplitude) {
        c.amplitude = values[v];
        c.frequency = frequency;
      } else {
        c.frequency = values[v];
        c.amplitude = 2.0 * std::numbers::pi * values[v] * strain_amplitude;
      }
      list.push_back(c);
    }
  return list;
}

Config Sweep::base_config(std::int64_t seed) const {
  Config c = base;
  c.random.seed = seed;
  c.vibration.enabled = false;
  return c;
}

Config Sweep::case_config(const SweepCase& sc) const {
  Config c = base;
  c.random.seed = sc.seed;
  c.vibration.enabled = true;
  c.vibration.amplitude = sc.amplitude;
  c.vibration.frequency = sc.frequency;
  return c;
}

}  // namespace vt
