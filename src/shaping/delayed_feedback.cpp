#include "slung/shaping/delayed_feedback.hpp"

#include <algorithm>
#include <cmath>
#include <numbers>

namespace slung {

double default_feedback_delay(double omega_d) { return 0.325 * 2.0 * std::numbers::pi / omega_d; }

std::size_t delay_steps_for(double delay, double dt) {
  return static_cast<std::size_t>(std::max(1.0, std::round(delay / dt)));
}

DelayedFeedback::DelayedFeedback(double gain, double delay, double length, double dt,
                                 double smoothing, double max_delay)
    : gain_(gain), length_(length), dt_(dt) {
  delay_steps_ = delay_steps_for(delay, dt);
  previous_delay_steps_ = delay_steps_;
  previous_length_ = length_;
  m_ = static_cast<std::size_t>(std::max(1.0, std::round(smoothing / dt)));
  window_ = m_;
  m_ = std::min(m_, delay_steps_);
  const std::size_t longest = std::max(delay_steps_, delay_steps_for(max_delay, dt));
  ring_.resize(longest + m_ + 1);
  reset(0.0, 0.0);
}

bool DelayedFeedback::retune(double delay, double length, double blend_time) {
  if (!(delay > 0.0) || !std::isfinite(delay) || !(length > 0.0) || !std::isfinite(length))
    return false;
  const std::size_t steps = delay_steps_for(delay, dt_);
  if (steps < m_ || steps + m_ + 1 > ring_.size()) return false;
  if (fading() && blend_time > 0.0) return false;
  previous_delay_steps_ = delay_steps_;
  previous_length_ = length_;
  delay_steps_ = steps;
  length_ = length;
  fade_ = blend_time > 0.0 ? 0.0 : 1.0;
  fade_step_ = blend_time > 0.0 ? dt_ / blend_time : 1.0;
  return true;
}

bool DelayedFeedback::set_gain_and_delay(double gain, double delay) {
  if (!std::isfinite(gain) || !(delay > 0.0) || !std::isfinite(delay)) return false;
  const std::size_t steps = delay_steps_for(delay, dt_);
  const std::size_t m = std::min(window_, steps);
  const std::size_t n = ring_.size();
  if (steps + m + 1 > n) {  // newest first into a longer ring, the oldest repeated
    std::vector<Vec2> grown(steps + m + 1);
    for (std::size_t j = 0; j < grown.size(); ++j)
      grown[grown.size() - 1 - j] = ring_[(head_ + n - std::min(j, n - 1)) % n];
    ring_.swap(grown);
    head_ = ring_.size() - 1;
  }
  gain_ = gain;
  m_ = m;
  delay_steps_ = previous_delay_steps_ = steps;
  previous_length_ = length_;
  fade_ = fade_step_ = 1.0;
  return true;
}

void DelayedFeedback::reset(double phi, double theta) {
  reset_direction(Vec2(std::sin(theta), -std::sin(phi)));
}

void DelayedFeedback::reset_direction(const Vec2& s) {
  std::fill(ring_.begin(), ring_.end(), s.allFinite() ? s : Vec2::Zero());
  head_ = 0;
  fade_ = 1.0;
  out_ = ReferenceSample{};
  const double k = gain_ * length_;
  out_.r << k * ring_[0](0), k * ring_[0](1), 0.0;
}

const ReferenceSample& DelayedFeedback::update(double phi, double theta) {
  return update_direction(Vec2(std::sin(theta), -std::sin(phi)));
}

const ReferenceSample& DelayedFeedback::update_direction(const Vec2& s) {
  const std::size_t n = ring_.size();
  const Vec2 previous = ring_[head_];
  head_ = (head_ + 1) % n;
  // a non-finite measurement repeats the previous sample: the output stays finite
  ring_[head_] = s.allFinite() ? s : previous;
  if (fade_ < 1.0) {
    fade_ = std::min(1.0, fade_ + fade_step_);
    const double w = fade_ * fade_ * (3.0 - 2.0 * fade_);
    const ReferenceSample a = evaluate(delay_steps_, length_);
    const ReferenceSample b = evaluate(previous_delay_steps_, previous_length_);
    out_.r = w * a.r + (1.0 - w) * b.r;
    out_.dr = w * a.dr + (1.0 - w) * b.dr;
    out_.ddr = w * a.ddr + (1.0 - w) * b.ddr;
    out_.dddr.setZero();
  } else {
    out_ = evaluate(delay_steps_, length_);
  }
  return out_;
}

ReferenceSample DelayedFeedback::evaluate(std::size_t delay_steps, double length) const {
  const std::size_t n = ring_.size();
  // the delayed sample k-D and the quadratic fit over k-D-m .. k-D+m (orthogonal terms)
  const Vec2& mid = ring_[(head_ + n - delay_steps) % n];
  const double m = static_cast<double>(m_);
  const double p2_mean = m * (m + 1.0) / 3.0;
  Vec2 s1 = Vec2::Zero(), s2 = Vec2::Zero();
  double n1 = 0.0, n2 = 0.0;
  for (std::size_t i = 0; i <= 2 * m_; ++i) {
    const double j = static_cast<double>(i) - m;  // > 0: newer
    const Vec2& x = ring_[(head_ + n - (delay_steps + m_ - i)) % n];
    const double p2 = j * j - p2_mean;
    s1 += j * x;
    s2 += p2 * x;
    n1 += j * j;
    n2 += p2 * p2;
  }
  const double k = gain_ * length;
  const Vec2 d1 = s1 / (n1 * dt_), d2 = 2.0 * s2 / (n2 * dt_ * dt_);
  ReferenceSample out;
  out.r << k * mid(0), k * mid(1), 0.0;  // (63)
  out.dr << k * d1(0), k * d1(1), 0.0;
  out.ddr << k * d2(0), k * d2(1), 0.0;
  out.dddr.setZero();
  return out;
}

void DelayedFeedback::visit_state(StateVisitor& v) {
  const std::size_t n = ring_.size();
  const std::size_t longest =
      fade_ < 1.0 ? std::max(delay_steps_, previous_delay_steps_) : delay_steps_;
  const std::size_t read = std::min(n, longest + m_);
  for (std::size_t j = 0; j < read; ++j)
    v("history", ring_[(head_ + n - j) % n], StateKind::kValue, static_cast<int>(j));
}

}  // namespace slung
