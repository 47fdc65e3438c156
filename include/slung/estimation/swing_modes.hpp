#pragma once
// The swing's frequency and damping ratio, segment by segment, from a series of load angles
// (a log's estimate, its truth): what a recorded flight says its pendulum did, to set beside
// what the model predicts (slung analyze's swing modes).
//
// The series is cut where it breaks (a gap, a restart of the filter) and into windows of
// `window` seconds on its clock's multiples of `window`, so that two series of one log (the
// estimate, the truth) share their windows; one shorter than half of that (a stretch's ends, a
// short stretch) is left out. In each window and
// for each angle, a second-order autoregression with an intercept, x_k = a1 x_k-1 + a2 x_k-2
// + c, is fitted by instrumental variables (x_k-3, x_k-4, 1: unbiased by white noise on the
// samples, where least squares would damp the swing) to the angle resampled (linear between
// the samples) at a step of a sixteenth of the period its crossings of the mean show (with a
// hysteresis of a third of its RMS, so that noise makes none; two crossings at least, else the
// samples' median step; at most 4096 samples a window); a complex pole pair z gives s = ln(z) / h,
// the natural frequency |s|, the damping ratio -Re(s) / |s| and the damped frequency Im(s) / (2
// pi). A window whose angle moves less than min_amplitude RMS about its mean, or whose poles are
// real, is not a swing (oscillatory false, the frequencies NaN).

#include <vector>

#include "slung/estimation/log_estimate.hpp"

namespace slung {

struct SwingSegment {
  double t_begin = 0.0, t_end = 0.0;  ///< [s]
  int axis = 0;                       ///< 0: phi_L, 1: theta_L
  bool oscillatory = false;
  double frequency_hz = 0.0;          ///< damped, as the swing is seen [Hz]
  double natural_frequency_hz = 0.0;  ///< [Hz]
  double damping_ratio = 0.0;         ///< [-]
  double amplitude_rms = 0.0;         ///< about the window's mean [rad]
  std::size_t samples = 0;            ///< of the resampled window
};

struct SwingModeOptions {
  double window = 20.0;          ///< [s]
  double min_amplitude = 0.002;  ///< [rad] RMS (about 0.1 deg)
};

/// The swing's segments in the rows (their load angles, split at after_gap and restarted).
std::vector<SwingSegment> swing_segments(const std::vector<LogEstimateRow>& rows,
                                         const SwingModeOptions& options = {});

/// One angle's fit over uniformly resampled samples x at step h [s] (the core of
/// swing_segments, for a series of any source).
SwingSegment fit_swing(const std::vector<double>& x, double h, double min_amplitude = 0.002);

}  // namespace slung
