#include "slung/control/angle_rate_filter.hpp"

#include <cmath>
#include <numbers>

namespace slung {

AngleRateFilter::AngleRateFilter(double cutoff, double dt)
    : cutoff_(cutoff), alpha_(std::exp(-2.0 * std::numbers::pi * cutoff * dt)), dt_(dt) {}

void AngleRateFilter::reset(const Vec2& angles, const Vec2& rates) {
  previous_ = angles;
  rates_ = rates;
}

bool AngleRateFilter::update(const Vec2& angles) {
  if (!angles.allFinite()) return false;
  rates_ = alpha_ * rates_ + (1.0 - alpha_) * (angles - previous_) / dt_;
  previous_ = angles;
  return true;
}

bool AngleRateFilter::update(const Vec2& angles, double dt) {
  if (!angles.allFinite() || !std::isfinite(dt) || !(dt > 0.0)) return false;
  const double a = std::exp(-2.0 * std::numbers::pi * cutoff_ * dt);
  rates_ = a * rates_ + (1.0 - a) * (angles - previous_) / dt;
  previous_ = angles;
  return true;
}

}  // namespace slung
