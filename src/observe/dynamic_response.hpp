// The dynamic response of the vibrated specimen, period by period (docs/model.md section 7):
// the first harmonic at f_v of the axial stress and of the compressive axial
// strain over each whole period, the loss angle by which the strain lags the
// stress, the dynamic modulus and the loss factor. The stroboscopic view of
// the vibration: how the specimen's stiffness and damping evolve.
#pragma once

#include <cstdint>
#include <optional>
#include <span>
#include <vector>

namespace vt {

// y(t) ~ mean + amplitude sin(omega t + phase).
struct Harmonic {
  double mean = 0.0, amplitude = 0.0, phase = 0.0;  // phase in rad
};

// The least-squares fit of mean + a sin(omega t) + b cos(omega t) to the
// samples: with samples evenly spread over whole periods it is the discrete
// Fourier coefficient at omega, and it stays exact for a pure harmonic when
// a period holds a non-integral number of sample intervals. Needs at least
// three samples not all at one phase (else all zero).
Harmonic first_harmonic(std::span<const double> t, std::span<const double> y, double omega);

// One vibration period's row of the `periods` table.
struct PeriodResponse {
  std::int64_t period = 0;          // 0 for the first period of the vibration
  double t_start = 0.0;             // s, run time at its start
  double sigma_z_mean = 0.0, sigma_z_amplitude = 0.0;  // Pa
  double eps_z_amplitude = 0.0;     // 1, of the compressive axial strain
  double phase_lag_deg = 0.0;       // by which the strain lags the stress
  double dynamic_modulus = 0.0;     // Pa, stress over strain amplitude
  double loss_factor = 0.0;         // tan(phase lag)
  double eps_z_mean = 0.0;          // 1, mean axial strain: what a cyclic test accumulates
  double eps_v_mean = 0.0, sliding_fraction_mean = 0.0, fabric_anisotropy_mean = 0.0;
  double granular_temperature_mean = 0.0, inertial_number_mean = 0.0;
  std::int64_t samples = 0;
};

// The samples of the period in progress; part of the run's state, so that
// a resumed run completes the period it was stopped in.
struct PeriodSamples {
  std::int64_t period = 0;
  std::vector<double> t, sigma_z, eps_z, eps_v, sliding_fraction, fabric_anisotropy;
  // Empty in a period a checkpoint of an older version began: NaN means.
  std::vector<double> granular_temperature, inertial_number;
  void clear();
  std::size_t size() const { return t.size(); }
};

// What one sample of the vibration adds to its period (sigma_z and eps_z:
// the vibrated axis's).
struct PeriodSample {
  double t = 0.0, sigma_z = 0.0, eps_z = 0.0, eps_v = 0.0;
  double sliding_fraction = 0.0, fabric_anisotropy = 0.0;
  double granular_temperature = 0.0, inertial_number = 0.0;
};

// One sample of the vibration, with `t0` the time the vibration started:
// when it is the first of a new period, the period before it is complete
// and its response is returned.
std::optional<PeriodResponse> add_period_sample(PeriodSamples& samples, double frequency,
                                                double t0, const PeriodSample& sample);

}  // namespace vt
