#include "slung/shaping/delayed_feedback.hpp"

#include <algorithm>
#include <cmath>
#include <numbers>

namespace slung {

double default_feedback_delay(double omega_d) { return 0.325 * 2.0 * std::numbers::pi / omega_d; }

DelayedFeedback::DelayedFeedback(double gain, double delay, double length, double dt)
    : gain_(gain), length_(length), dt_(dt) {
  delay_steps_ = static_cast<std::size_t>(std::max(1.0, std::round(delay / dt)));
  ring_.resize(delay_steps_ + 2);
  reset(0.0, 0.0);
}

void DelayedFeedback::reset(double phi, double theta) {
  std::fill(ring_.begin(), ring_.end(), Vec2(std::sin(theta), -std::sin(phi)));
  head_ = 0;
  out_ = ReferenceSample{};
  const double k = gain_ * length_;
  out_.r << k * ring_[0](0), k * ring_[0](1), 0.0;
}

const ReferenceSample& DelayedFeedback::update(double phi, double theta) {
  const std::size_t n = ring_.size();
  const Vec2 previous = ring_[head_];
  head_ = (head_ + 1) % n;
  // a non-finite measurement repeats the previous sample: the output stays finite
  ring_[head_] =
      std::isfinite(phi) && std::isfinite(theta) ? Vec2(std::sin(theta), -std::sin(phi)) : previous;
  // samples at k-D+1, k-D, k-D-1
  const Vec2& newer = ring_[(head_ + n - (delay_steps_ - 1)) % n];
  const Vec2& mid = ring_[(head_ + n - delay_steps_) % n];
  const Vec2& older = ring_[(head_ + n - delay_steps_ - 1) % n];
  const double k = gain_ * length_;
  out_.r << k * mid(0), k * mid(1), 0.0;  // (63)
  out_.dr << k * (newer(0) - older(0)) / (2.0 * dt_), k * (newer(1) - older(1)) / (2.0 * dt_), 0.0;
  out_.ddr << k * (newer(0) - 2.0 * mid(0) + older(0)) / (dt_ * dt_),
      k * (newer(1) - 2.0 * mid(1) + older(1)) / (dt_ * dt_), 0.0;
  out_.dddr.setZero();
  return out_;
}

}  // namespace slung
