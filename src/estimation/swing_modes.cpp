#include "slung/estimation/swing_modes.hpp"

#include <Eigen/Dense>
#include <algorithm>
#include <cmath>
#include <complex>
#include <limits>
#include <numbers>

namespace slung {

namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
constexpr std::size_t kMaxSamples = 4096;  // of a window's resampled angle

// the period the upward crossings of x - mean show over the samples (NaN: fewer than two),
// with a hysteresis of a third of the RMS about the mean, so that noise makes no crossings: a
// crossing of +band counts once the signal has been below -band
double crossing_period(const std::vector<double>& t, const std::vector<double>& x) {
  double mean = 0.0, var = 0.0;
  for (double v : x) mean += v;
  mean /= static_cast<double>(x.size());
  for (double v : x) var += (v - mean) * (v - mean);
  const double band = std::sqrt(var / static_cast<double>(x.size())) / 3.0;
  std::vector<double> up;
  bool armed = false;
  for (std::size_t i = 1; i < x.size(); ++i) {
    if (x[i] - mean < -band) armed = true;
    if (armed && x[i - 1] - mean < band && x[i] - mean >= band) {
      const double w = (mean + band - x[i - 1]) / (x[i] - x[i - 1]);
      up.push_back(t[i - 1] + w * (t[i] - t[i - 1]));
      armed = false;
    }
  }
  if (up.size() < 2) return kNaN;
  return (up.back() - up.front()) / static_cast<double>(up.size() - 1);
}

// at t0 + k h (k counted: a step below the time's resolution cannot stall it)
std::vector<double> resample(const std::vector<double>& t, const std::vector<double>& x, double h) {
  std::vector<double> out;
  const double span = t.back() - t.front();
  const auto n = static_cast<std::size_t>(std::floor(span / h)) + 1;
  out.reserve(n);
  std::size_t j = 0;
  for (std::size_t k = 0; k < n; ++k) {
    const double s = t.front() + static_cast<double>(k) * h;
    while (j + 1 < t.size() && t[j + 1] < s) ++j;
    if (j + 1 >= t.size()) {
      out.push_back(x.back());
      break;
    }
    const double w = t[j + 1] > t[j] ? (s - t[j]) / (t[j + 1] - t[j]) : 0.0;
    out.push_back(x[j] + std::clamp(w, 0.0, 1.0) * (x[j + 1] - x[j]));
  }
  return out;
}

double median_step(const std::vector<double>& t) {
  std::vector<double> d;
  for (std::size_t i = 1; i < t.size(); ++i)
    if (t[i] > t[i - 1]) d.push_back(t[i] - t[i - 1]);
  if (d.empty()) return kNaN;
  std::nth_element(d.begin(), d.begin() + static_cast<std::ptrdiff_t>(d.size() / 2), d.end());
  return d[d.size() / 2];
}

}  // namespace

SwingSegment fit_swing(const std::vector<double>& x, double h, double min_amplitude) {
  SwingSegment s;
  s.samples = x.size();
  s.frequency_hz = s.natural_frequency_hz = s.damping_ratio = kNaN;
  if (x.size() < 8 || !(h > 0.0)) return s;
  double mean = 0.0;
  for (double v : x) mean += v;
  mean /= static_cast<double>(x.size());
  double var = 0.0;
  for (double v : x) var += (v - mean) * (v - mean);
  s.amplitude_rms = std::sqrt(var / static_cast<double>(x.size()));
  if (!(s.amplitude_rms >= min_amplitude)) return s;
  // x_k on (x_k-1, x_k-2, 1), about the mean, by instrumental variables (x_k-3, x_k-4, 1):
  // noise on the samples, white at the resampled step, is in x_k-1 and x_k-2 but not in the
  // instruments, so the fit is not biased by it (least squares would damp the swing more, the
  // more noise: by 0.1 at a signal-to-noise ratio of 12, measured)
  Eigen::Matrix3d A = Eigen::Matrix3d::Zero();
  Eigen::Vector3d b = Eigen::Vector3d::Zero();
  for (std::size_t k = 4; k < x.size(); ++k) {
    const Eigen::Vector3d r(x[k - 1] - mean, x[k - 2] - mean, 1.0);
    const Eigen::Vector3d z(x[k - 3] - mean, x[k - 4] - mean, 1.0);
    A += z * r.transpose();
    b += z * (x[k] - mean);
  }
  const Eigen::Vector3d a = A.colPivHouseholderQr().solve(b);
  if (!a.allFinite()) return s;
  const double disc = a(0) * a(0) + 4.0 * a(1);
  if (disc >= 0.0 || a(1) >= 0.0) return s;  // real poles: no swing
  const std::complex<double> z(0.5 * a(0), 0.5 * std::sqrt(-disc));
  const std::complex<double> p = std::log(z) / h;
  const double wn = std::abs(p);
  if (!(wn > 0.0) || !std::isfinite(wn)) return s;
  s.oscillatory = true;
  s.natural_frequency_hz = wn / (2.0 * std::numbers::pi);
  s.damping_ratio = -p.real() / wn;
  s.frequency_hz = std::abs(p.imag()) / (2.0 * std::numbers::pi);
  return s;
}

std::vector<SwingSegment> swing_segments(const std::vector<LogEstimateRow>& rows,
                                         const SwingModeOptions& o) {
  std::vector<SwingSegment> out;
  const auto window_done = [&](std::size_t from, std::size_t to) {  // rows [from, to)
    if (to - from < 8) return;
    std::vector<double> t, ang[2];
    for (std::size_t i = from; i < to; ++i) {
      if (!std::isfinite(rows[i].load.phi) || !std::isfinite(rows[i].load.theta)) continue;
      if (!t.empty() && !(rows[i].t > t.back())) continue;
      t.push_back(rows[i].t);
      ang[0].push_back(rows[i].load.phi);
      ang[1].push_back(rows[i].load.theta);
    }
    if (t.size() < 8) return;
    for (int axis = 0; axis < 2; ++axis) {
      double h = crossing_period(t, ang[axis]) / 16.0;
      if (!(h > 0.0) || !std::isfinite(h)) h = median_step(t);
      h = std::max(h, median_step(t));  // never finer than the samples
      // and at most kMaxSamples over the window (stamps microseconds apart: bounded work)
      h = std::max(h, (t.back() - t.front()) / static_cast<double>(kMaxSamples));
      if (!(h > 0.0) || !std::isfinite(h)) continue;
      SwingSegment s = fit_swing(resample(t, ang[axis], h), h, o.min_amplitude);
      s.t_begin = t.front();
      s.t_end = t.back();
      s.axis = axis;
      out.push_back(s);
    }
  };
  std::size_t begin = 0;
  for (std::size_t i = 0; i <= rows.size(); ++i) {
    const bool breaks = i == rows.size() || (i > begin && (rows[i].after_gap || rows[i].restarted));
    // windows on the clock's multiples of `window`, so that two series of one log line up
    const bool full = i < rows.size() && i > begin &&
                      std::floor(rows[i].t / o.window) != std::floor(rows[begin].t / o.window);
    if (!breaks && !full) continue;
    if (i > begin && rows[i - 1].t - rows[begin].t >= 0.5 * o.window) window_done(begin, i);
    begin = i;
  }
  return out;
}

}  // namespace slung
