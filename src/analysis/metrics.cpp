#include "slung/analysis/metrics.hpp"

#include <algorithm>
#include <cmath>
#include <numbers>

namespace slung {

void MetricsAccumulator::reset() { *this = MetricsAccumulator{}; }

void MetricsAccumulator::add(const StepRecord& rec) {
  const double err = (rec.plant.p_N - rec.reference.r).norm();
  const double swing = swing_angle(rec.plant) * 180.0 / std::numbers::pi;
  ++n_;
  err_sum_ += err;
  err_sq_ += err * err;
  err_max_ = std::max(err_max_, err);
  swing_sq_ += swing * swing;
  swing_max_ = std::max(swing_max_, swing);
  if (rec.control.status != ControlStatus::kOk &&
      rec.control.status != ControlStatus::kForceLimited)
    ++faults_;
  last_p_ = rec.plant.p_N;
  last_w_hat_ = rec.control.wind_estimate_N;
}

RunMetrics MetricsAccumulator::finish(const Vec3& final_waypoint_N, const Vec3& wind_N) const {
  RunMetrics m;
  m.samples = n_;
  m.controller_faults = faults_;
  if (n_ == 0) return m;
  const double n = static_cast<double>(n_);
  m.tracking_error_mean_m = err_sum_ / n;
  m.tracking_error_rms_m = std::sqrt(err_sq_ / n);
  m.tracking_error_max_m = err_max_;
  m.swing_peak_deg = swing_max_;
  m.swing_rms_deg = std::sqrt(swing_sq_ / n);
  m.final_position_error_m = (last_p_ - final_waypoint_N).norm();
  m.wind_estimate_error_N = (wind_N - last_w_hat_).norm();
  return m;
}

}  // namespace slung
