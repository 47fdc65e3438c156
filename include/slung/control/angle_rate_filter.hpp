#pragma once
// Load-angle rates from sampled angles: a backward difference through a first-order low-pass,
//
//   rate_k = a rate_{k-1} + (1 - a) (angle_k - angle_{k-1}) / dt,   a = exp(-2 pi f_c dt),
//
// used wherever encoder angles become the rates the controller needs (the simulated sensors
// and the flight bridge). A non-finite sample is refused and leaves the filter as it was, so
// the filter never holds a NaN.

#include "slung/core/loop_state.hpp"
#include "slung/core/types.hpp"

namespace slung {

class AngleRateFilter {
 public:
  /// cutoff: f_c [Hz]; dt: the sample period [s].
  AngleRateFilter(double cutoff, double dt);

  /// Start at these angles [rad] and rates [rad/s].
  void reset(const Vec2& angles, const Vec2& rates = Vec2::Zero());
  /// One sample [rad]; returns false (and changes nothing) if it is not finite.
  bool update(const Vec2& angles);
  /// One sample [rad] taken dt [s] after the previous one (dt > 0 and finite); returns false
  /// (and changes nothing) if the sample or dt is not.
  bool update(const Vec2& angles, double dt);

  const Vec2& rates() const { return rates_; }  ///< [rad/s]
  /// The last sample and the rates (core/loop_state.hpp).
  void visit_state(StateVisitor& v) {
    v("previous", previous_);
    v("rates", rates_);
  }

 private:
  bool step(const Vec2& angles, double a, double dt);  // the difference through the low-pass
  double cutoff_ = 0.0, alpha_ = 0.0, dt_ = 1.0;
  Vec2 previous_ = Vec2::Zero(), rates_ = Vec2::Zero();
};

}  // namespace slung
