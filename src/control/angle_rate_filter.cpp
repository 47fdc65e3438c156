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

bool AngleRateFilter::update(const Vec2& angles) { return step(angles, alpha_, dt_); }

bool AngleRateFilter::update(const Vec2& angles, double dt) {
  if (!std::isfinite(dt) || !(dt > 0.0)) return false;
  return step(angles, std::exp(-2.0 * std::numbers::pi * cutoff_ * dt), dt);
}

bool AngleRateFilter::step(const Vec2& angles, double a, double dt) {
  if (!angles.allFinite()) return false;
  rates_ = a * rates_ + (1.0 - a) * (angles - previous_) / dt;
  previous_ = angles;
  return true;
}

}  // namespace slung
