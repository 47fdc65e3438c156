#include "slung/shaping/sigmoid_schedule.hpp"

#include <algorithm>
#include <cmath>

namespace slung {

double logistic(double p, double k, double p_c) { return 1.0 / (1.0 + std::exp(-k * (p - p_c))); }

SigmoidSchedule::SigmoidSchedule(const SigmoidScheduleParams& params, double dt) : params_(params) {
  const auto n = static_cast<std::size_t>(std::max(0.0, std::round(params.window / dt)));
  below_.resize(n + 1);
  reset();
}

void SigmoidSchedule::reset() {
  std::fill(below_.begin(), below_.end(), static_cast<unsigned char>(1));
  count_ = below_.size();
  head_ = 0;
  p_ = 1.0;
  gain_ = logistic(p_, params_.k, params_.p_c);
}

double SigmoidSchedule::update(double a) {
  head_ = (head_ + 1) % below_.size();
  count_ -= below_[head_];
  below_[head_] = a < params_.threshold ? 1 : 0;  // a NaN counts as not below
  count_ += below_[head_];
  p_ = static_cast<double>(count_) / static_cast<double>(below_.size());  // (67)
  gain_ = logistic(p_, params_.k, params_.p_c);                           // (68)
  return gain_;
}

}  // namespace slung
