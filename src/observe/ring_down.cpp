#include "observe/ring_down.hpp"

#include <algorithm>
#include <cmath>
#include <complex>
#include <numbers>
#include <vector>

namespace vt {

namespace {

constexpr double kTwoPi = 2.0 * std::numbers::pi;

// y less its least-squares straight line in t.
std::vector<double> detrended(std::span<const double> t, std::span<const double> y) {
  const double n = static_cast<double>(t.size());
  double st = 0, sy = 0, stt = 0, sty = 0;
  for (std::size_t j = 0; j < t.size(); ++j) {
    st += t[j], sy += y[j], stt += t[j] * t[j], sty += t[j] * y[j];
  }
  const double slope = (n * sty - st * sy) / (n * stt - st * st);
  const double intercept = (sy - slope * st) / n;
  std::vector<double> out(t.size());
  for (std::size_t j = 0; j < t.size(); ++j) out[j] = y[j] - (intercept + slope * t[j]);
  return out;
}

double spectrum(std::span<const double> t, const std::vector<double>& signal, double f) {
  std::complex<double> sum = 0.0;
  for (std::size_t j = 0; j < t.size(); ++j)
    sum += signal[j] * std::polar(1.0, -kTwoPi * f * (t[j] - t[0]));
  return std::abs(sum);
}

}  // namespace

RingDown analyse_ring_down(std::span<const double> t, std::span<const double> y) {
  RingDown r;
  const std::size_t n = t.size();
  if (n < 16 || y.size() != n) return r;
  const double record = t[n - 1] - t[0], dt = record / static_cast<double>(n - 1);
  // Read from the signal's rate: after a pulse a packing also settles to
  // a new rest (a step that relaxes, not a mode), which the rate all but
  // removes while it keeps every mode's frequency and decay. No taper: a
  // ring-down is all at the record's start, which a window centred on the
  // record would weigh away; it has died out by the end.
  std::vector<double> rate(n);
  for (std::size_t j = 0; j < n; ++j) {
    const std::size_t a = j == 0 ? 0 : j - 1, b = j + 1 == n ? j : j + 1;
    rate[j] = (y[b] - y[a]) / (t[b] - t[a]);
  }
  const std::vector<double> signal = detrended(t, rate);

  // Scan from 2 cycles per record to a quarter of the sampling rate, at a
  // quarter of the record's resolution, then a parabola through the peak.
  const double f_low = 2.0 / record, f_high = 0.25 / dt, step = 0.25 / record;
  double best = -1.0, f_best = f_low;
  for (double f = f_low; f <= f_high; f += step)
    if (const double a = spectrum(t, signal, f); a > best) best = a, f_best = f;
  const double below = spectrum(t, signal, f_best - step);
  const double above = spectrum(t, signal, f_best + step);
  const double curvature = below - 2.0 * best + above;
  r.frequency = f_best + (curvature < 0.0 ? 0.5 * step * (below - above) / curvature : 0.0);
  r.cycles = r.frequency * record;

  // The mode's envelope: the signal demodulated at its frequency, averaged
  // over one period (which removes the other modes and the 2f image).
  const auto per_period = std::max<std::size_t>(
      1, static_cast<std::size_t>(std::llround(1.0 / (r.frequency * dt))));
  if (per_period * 2 >= n) return r;
  std::vector<std::complex<double>> demodulated(n);
  for (std::size_t j = 0; j < n; ++j)
    demodulated[j] = signal[j] * std::polar(1.0, -kTwoPi * r.frequency * (t[j] - t[0]));
  std::vector<double> te, envelope;
  std::complex<double> running = 0.0;
  for (std::size_t j = 0; j < n; ++j) {
    running += demodulated[j];
    if (j >= per_period) running -= demodulated[j - per_period];
    if (j + 1 >= per_period) {
      te.push_back(0.5 * (t[j + 1 - per_period] + t[j]));
      envelope.push_back(2.0 * std::abs(running) / static_cast<double>(per_period));
    }
  }
  // From the envelope's peak (the pulse's end) while above a fifth of it.
  const auto peak = static_cast<std::size_t>(
      std::max_element(envelope.begin(), envelope.end()) - envelope.begin());
  double st = 0, sl = 0, stt = 0, stl = 0, m = 0;
  for (std::size_t j = peak; j < envelope.size() && envelope[j] > 0.2 * envelope[peak]; ++j) {
    const double l = std::log(envelope[j]);
    st += te[j], sl += l, stt += te[j] * te[j], stl += te[j] * l, m += 1.0;
  }
  if (m < 3.0) return r;
  const double slope = (m * stl - st * sl) / (m * stt - st * st);
  r.damping_ratio = -slope / (kTwoPi * r.frequency);
  return r;
}

}  // namespace vt
