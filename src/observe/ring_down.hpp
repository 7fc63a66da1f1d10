// The free vibration of a specimen after a pulse: its dominant frequency
// and the damping ratio of that mode, from a sampled signal (the axial
// stress) alone. What `vibrotriax modes` reports as the first axial mode.
#pragma once

#include <span>

namespace vt {

struct RingDown {
  double frequency = 0.0;      // Hz, of the largest peak of the spectrum
  double damping_ratio = 0.0;  // zeta, from the decay of that mode's envelope
  double cycles = 0.0;         // periods of the mode the record holds
  // Whether it rang: a peak inside the scan (not at its lowest edge, which
  // a signal without a mode puts it on) and a damping ratio below 1 (an
  // overdamped response has no mode to measure).
  bool rang() const { return frequency > 0.0 && cycles > 3.0 && damping_ratio > 0.0 &&
                             damping_ratio < 1.0; }
};

// `t` in s (evenly spaced), `y` the signal, read from its rate dy/dt
// (central differences) less the rate's linear trend: the frequency is the
// largest peak of its spectrum (untapered) above two cycles per record
// (refined between scan points), and the damping ratio comes from a
// straight-line fit to the log of the mode's envelope (the rate
// demodulated at that frequency, averaged over each period) where it
// stands above a fifth of its peak: envelope ~ exp(-zeta 2 pi f t). Zeros
// when the record is too short (fewer than 16 samples).
RingDown analyse_ring_down(std::span<const double> t, std::span<const double> y);

}  // namespace vt
