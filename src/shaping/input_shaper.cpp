#include "slung/shaping/input_shaper.hpp"

#include <algorithm>
#include <cmath>
#include <complex>
#include <numbers>

namespace slung {

const char* to_string(ShaperType type) {
  switch (type) {
    case ShaperType::kZV:
      return "zv";
    case ShaperType::kZVD:
      return "zvd";
    case ShaperType::kEI:
      return "ei";
  }
  return "unknown";
}

ShaperImpulses design_shaper(ShaperType type, double omega_n, double zeta, double V) {
  zeta = std::clamp(zeta, 0.0, 0.99);
  const double wd = omega_n * std::sqrt(1.0 - zeta * zeta);
  const double half = std::numbers::pi / wd;                                           // (59)
  const double K = std::exp(-zeta * std::numbers::pi / std::sqrt(1.0 - zeta * zeta));  // (61)
  ShaperImpulses s;
  switch (type) {
    case ShaperType::kZV:  // (59)-(60)
      s.count = 2;
      s.time = {0.0, half, 0.0, 0.0};
      s.amplitude = {1.0 / (1.0 + K), K / (1.0 + K), 0.0, 0.0};
      break;
    case ShaperType::kZVD: {
      s.count = 3;
      const double n = (1.0 + K) * (1.0 + K);
      s.time = {0.0, half, 2.0 * half, 0.0};
      s.amplitude = {1.0 / n, 2.0 * K / n, K * K / n, 0.0};
      break;
    }
    case ShaperType::kEI: {
      s.count = 3;
      const double a1 = (1.0 + V) / 4.0, a2 = (1.0 - V) / 2.0 * K, a3 = (1.0 + V) / 4.0 * K * K;
      const double n = a1 + a2 + a3;
      s.time = {0.0, half, 2.0 * half, 0.0};
      s.amplitude = {a1 / n, a2 / n, a3 / n, 0.0};
      break;
    }
  }
  return s;
}

double residual_vibration(const ShaperImpulses& s, double omega, double zeta) {
  const double wd = omega * std::sqrt(std::max(0.0, 1.0 - zeta * zeta));
  std::complex<double> sum = 0.0;
  for (int i = 0; i < s.count; ++i) {
    const auto k = static_cast<std::size_t>(i);
    sum += s.amplitude[k] * std::exp(zeta * omega * s.time[k]) *
           std::complex<double>(std::cos(wd * s.time[k]), std::sin(wd * s.time[k]));
  }
  return std::exp(-zeta * omega * s.duration()) * std::abs(sum);
}

InputShaper::InputShaper(const ShaperImpulses& impulses, double dt, double max_duration)
    : impulses_(impulses), previous_(impulses), dt_(dt) {
  const double longest = std::max(impulses_.duration(), max_duration);
  const auto steps = static_cast<std::size_t>(std::ceil(longest / dt_)) + 2;
  ring_.resize(steps);
  reset(ReferenceSample{});
}

void InputShaper::reset(const ReferenceSample& initial) {
  initial_.s = initial;
  initial_.snap.setZero();
  std::fill(ring_.begin(), ring_.end(), initial_);
  head_ = 0;
  filled_ = 0;
  out_ = initial;
  fade_ = 1.0;
}

bool InputShaper::retune(const ShaperImpulses& impulses, double blend_time) {
  if (!(impulses.duration() / dt_ + 2.0 <= static_cast<double>(ring_.size()))) return false;
  if (fading() && blend_time > 0.0) return false;
  previous_ = impulses_;
  impulses_ = impulses;
  fade_ = blend_time > 0.0 ? 0.0 : 1.0;
  fade_step_ = blend_time > 0.0 ? dt_ / blend_time : 1.0;
  return true;
}

void InputShaper::convolve(const ShaperImpulses& impulses, double weight) {
  for (int i = 0; i < impulses.count; ++i) {
    const auto k = static_cast<std::size_t>(i);
    const ReferenceSample d = delayed(impulses.time[k]);
    const double a = weight * impulses.amplitude[k];
    out_.r += a * d.r;
    out_.dr += a * d.dr;
    out_.ddr += a * d.ddr;
    out_.dddr += a * d.dddr;
  }
}

ReferenceSample InputShaper::delayed(double delay) const {
  // newest sample at or before t - delay, then back by the remainder with Taylor
  const double steps = delay / dt_;
  auto m = static_cast<std::size_t>(std::floor(steps + 1e-9));
  double frac = (steps - static_cast<double>(m)) * dt_;
  if (frac < 1e-12) frac = 0.0;
  if (frac > 0.0) ++m, frac = dt_ - frac;  // go forward from the older sample
  if (m >= filled_) return initial_.s;     // before the history began: at rest
  const ReferenceHistorySample& h = ring_[(head_ + ring_.size() - m) % ring_.size()];
  if (frac == 0.0) return h.s;
  const double d = frac, d2 = d * d / 2.0, d3 = d * d * d / 6.0, d4 = d * d * d * d / 24.0;
  ReferenceSample o;
  o.r = h.s.r + d * h.s.dr + d2 * h.s.ddr + d3 * h.s.dddr + d4 * h.snap;
  o.dr = h.s.dr + d * h.s.ddr + d2 * h.s.dddr + d3 * h.snap;
  o.ddr = h.s.ddr + d * h.s.dddr + d2 * h.snap;
  o.dddr = h.s.dddr + d * h.snap;
  return o;
}

const ReferenceSample& InputShaper::update(const ReferenceSample& unshaped, const Vec3& snap) {
  head_ = (head_ + 1) % ring_.size();
  ring_[head_] = ReferenceHistorySample{unshaped, snap};
  filled_ = std::min(filled_ + 1, ring_.size());
  out_ = ReferenceSample{};
  out_.r.setZero();
  if (fade_ < 1.0) {
    // a retune's cross-fade: the weights sum to 1, so a reference at rest stays at rest
    fade_ = std::min(1.0, fade_ + fade_step_);
    const double w = fade_ * fade_ * (3.0 - 2.0 * fade_);
    convolve(impulses_, w);
    convolve(previous_, 1.0 - w);
  } else {
    convolve(impulses_, 1.0);
  }
  return out_;
}

}  // namespace slung
