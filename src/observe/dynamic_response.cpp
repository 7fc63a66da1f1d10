#include "observe/dynamic_response.hpp"

#include <array>
#include <cmath>
#include <numbers>

namespace vt {

Harmonic first_harmonic(std::span<const double> t, std::span<const double> y, double omega) {
  // Normal equations of the fit y = c + a s + b k, s = sin(omega t), k = cos(omega t).
  std::array<double, 9> m{};
  std::array<double, 3> r{};
  for (std::size_t j = 0; j < t.size(); ++j) {
    const double basis[3] = {1.0, std::sin(omega * t[j]), std::cos(omega * t[j])};
    for (std::size_t p = 0; p < 3; ++p) {
      r[p] += basis[p] * y[j];
      for (std::size_t q = 0; q < 3; ++q) m[3 * p + q] += basis[p] * basis[q];
    }
  }
  // Cramer's rule on the symmetric 3x3 system.
  const auto det3 = [](const std::array<double, 9>& a) {
    return a[0] * (a[4] * a[8] - a[5] * a[7]) - a[1] * (a[3] * a[8] - a[5] * a[6]) +
           a[2] * (a[3] * a[7] - a[4] * a[6]);
  };
  const double det = det3(m);
  if (t.size() < 3 || !(std::abs(det) > 1e-12 * std::pow(static_cast<double>(t.size()), 3)))
    return {};
  std::array<double, 3> x{};
  for (std::size_t col = 0; col < 3; ++col) {
    std::array<double, 9> mc = m;
    for (std::size_t row = 0; row < 3; ++row) mc[3 * row + col] = r[row];
    x[col] = det3(mc) / det;
  }
  return {x[0], std::hypot(x[1], x[2]), std::atan2(x[2], x[1])};
}

void PeriodSamples::clear() {
  for (auto* v : {&t, &sigma_z, &eps_z, &eps_v, &sliding_fraction, &fabric_anisotropy,
                  &granular_temperature, &inertial_number})
    v->clear();
}

namespace {

double mean(const std::vector<double>& v) {
  double s = 0.0;
  for (const double x : v) s += x;
  return v.empty() ? 0.0 : s / static_cast<double>(v.size());
}

// The mean of a quantity the period's first samples may lack.
double mean_of_all(const std::vector<double>& v, std::size_t samples) {
  return v.size() == samples ? mean(v) : NAN;
}

PeriodResponse respond(const PeriodSamples& s, double frequency, double t0) {
  const double omega = 2.0 * std::numbers::pi * frequency;
  std::vector<double> since(s.t.size()), compression(s.t.size());
  for (std::size_t j = 0; j < s.t.size(); ++j) {
    since[j] = s.t[j] - t0;
    compression[j] = -s.eps_z[j];  // compression positive, as the stress
  }
  const Harmonic stress = first_harmonic(since, s.sigma_z, omega);
  const Harmonic strain = first_harmonic(since, compression, omega);
  PeriodResponse r;
  r.period = s.period;
  r.t_start = t0 + static_cast<double>(s.period) / frequency;
  r.sigma_z_mean = stress.mean;
  r.sigma_z_amplitude = stress.amplitude;
  r.eps_z_amplitude = strain.amplitude;
  // Wrapped into (-180, 180]: the stress leads by the loss angle.
  double lag = (stress.phase - strain.phase) * 180.0 / std::numbers::pi;
  lag -= 360.0 * std::floor((lag + 180.0) / 360.0);
  r.phase_lag_deg = lag == -180.0 ? 180.0 : lag;
  r.dynamic_modulus = strain.amplitude > 0.0 ? stress.amplitude / strain.amplitude : 0.0;
  r.loss_factor = std::tan(r.phase_lag_deg * std::numbers::pi / 180.0);
  r.eps_z_mean = mean(s.eps_z);
  r.eps_v_mean = mean(s.eps_v);
  r.sliding_fraction_mean = mean(s.sliding_fraction);
  r.fabric_anisotropy_mean = mean(s.fabric_anisotropy);
  r.granular_temperature_mean = mean_of_all(s.granular_temperature, s.size());
  r.inertial_number_mean = mean_of_all(s.inertial_number, s.size());
  r.samples = static_cast<std::int64_t>(s.size());
  return r;
}

}  // namespace

std::optional<PeriodResponse> add_period_sample(PeriodSamples& samples, double frequency,
                                                double t0, const PeriodSample& sample) {
  // The period a sample falls in, from its time: [t0 + k T, t0 + (k+1) T),
  // where a sample within a thousandth of a period of k T (the step count
  // of the stage rounds its length) starts period k.
  const double phase = (sample.t - t0) * frequency;
  const auto period = static_cast<std::int64_t>(std::floor(phase + 1e-3));
  std::optional<PeriodResponse> done;
  if (period != samples.period) {
    if (samples.size() >= 4) done = respond(samples, frequency, t0);
    samples.clear();
    samples.period = period;
  }
  samples.t.push_back(sample.t);
  samples.sigma_z.push_back(sample.sigma_z);
  samples.eps_z.push_back(sample.eps_z);
  samples.eps_v.push_back(sample.eps_v);
  samples.sliding_fraction.push_back(sample.sliding_fraction);
  samples.fabric_anisotropy.push_back(sample.fabric_anisotropy);
  samples.granular_temperature.push_back(sample.granular_temperature);
  samples.inertial_number.push_back(sample.inertial_number);
  return done;
}

}  // namespace vt
