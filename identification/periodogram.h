#pragma once
// The dominant frequency of a sampled sine, as the motor fit reads the frequency of its
// open-loop logs (identification/motor_fit.h, SineLog::frequency_hz()):
//
// 1. The periodogram's peak: |FFT|² of the mean-free signal, zero-padded to a power of two
//    ≥ 4n, over bins 1 … N/2 − 1; refined by a parabola through the log power of the peak
//    bin and its neighbours (shift within ±½ bin).
// 2. With few periods that peak is pulled by the negative-frequency image, the least-squares
//    sine u ≈ a·sin(2πft) + b·cos(2πft) + c is not: f minimises its residual within one bin
//    (1/(n·Δt)) either side of the peak (golden section, ≤ 40 steps, to 1e-6 relative).
//
// Δt is the mean sample spacing (time_s.back() − time_s.front())/(n − 1): the samples are
// expected uniform and time_s increasing, voltage_v as long as time_s (not checked; the motor
// fit validates its logs first). Fewer than 8 samples, or no peak above DC (a constant
// signal), give 0.
//
//   const double f_hz = dominant_frequency_hz(log.time_s, log.voltage_v);
//   // a 7.3 Hz cosine sampled at 1 kHz for 10 s: 7.3 within 1e-4

#include <vector>

namespace ipamacs::identification {

/// The dominant frequency [Hz] of the samples voltage_v at times time_s [s] (see above).
double dominant_frequency_hz(const std::vector<double>& time_s,
                             const std::vector<double>& voltage_v);

}  // namespace ipamacs::identification
