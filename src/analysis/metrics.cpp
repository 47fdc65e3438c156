#include "slung/analysis/metrics.hpp"

#include <algorithm>
#include <cmath>
#include <numbers>

namespace slung {

namespace {
constexpr double kDeparted = 0.05;  // [m/s] nominal reference speed that counts as moving
}  // namespace

MetricsAccumulator::MetricsAccumulator(const Vec3& final_waypoint_N, std::size_t waypoint_count,
                                       const AnalysisParams& analysis)
    : goal_(final_waypoint_N),
      last_index_(waypoint_count > 0 ? waypoint_count - 1 : 0),
      analysis_(analysis) {}

void MetricsAccumulator::add(const StepRecord& rec) {
  const double err = (rec.plant.p_N - rec.reference.r).norm();
  const double swing = swing_angle(rec.plant) * 180.0 / std::numbers::pi;
  const double t = rec.t;
  ++n_;
  err_sum_ += err;
  err_sq_ += err * err;
  err_max_ = std::max(err_max_, err);
  swing_sq_ += swing * swing;
  swing_max_ = std::max(swing_max_, swing);
  speed_peak_ = std::max(speed_peak_, rec.reference.dr.norm());
  if (swing >= analysis_.settle_threshold) last_exceed_t_ = t;
  last_t_ = t;

  // departure and arrival of the nominal and of the controller's reference
  if (departure_t_ < 0.0 && rec.nominal.dr.norm() > kDeparted) departure_t_ = t;
  const bool last_leg = departure_t_ >= 0.0 && rec.waypoint_index >= last_index_;
  if (last_leg && arrival_nominal_t_ < 0.0 &&
      (rec.nominal.r - goal_).norm() <= analysis_.arrival_tolerance)
    arrival_nominal_t_ = t;
  if (last_leg && arrival_reference_t_ < 0.0 &&
      (rec.reference.r - goal_).norm() <= analysis_.arrival_tolerance)
    arrival_reference_t_ = t;

  // residual window
  bool in_window = false;
  if (analysis_.residual_window == ResidualWindow::kAfterArrival)
    in_window = arrival_nominal_t_ >= 0.0 && t >= arrival_nominal_t_ + 10.0 - 1e-9 &&
                t <= arrival_nominal_t_ + 30.0 + 1e-9;
  else
    in_window = departure_t_ >= 0.0;
  if (in_window) {
    ++residual_n_;
    residual_sq_ += swing * swing;
    residual_max_ = std::max(residual_max_, swing);
  }

  if (rec.control.status != ControlStatus::kOk &&
      rec.control.status != ControlStatus::kForceLimited)
    ++faults_;
  last_p_ = rec.plant.p_N;
  last_w_hat_ = rec.control.wind_estimate_N;
}

RunMetrics MetricsAccumulator::finish(const Vec3& wind_N) const {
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
  m.final_position_error_m = (last_p_ - goal_).norm();
  m.wind_estimate_error_N = (wind_N - last_w_hat_).norm();
  m.reference_speed_peak_mps = speed_peak_;
  if (residual_n_ > 0) {
    m.swing_residual_rms_deg = std::sqrt(residual_sq_ / static_cast<double>(residual_n_));
    m.swing_residual_max_deg = residual_max_;
  }
  // settled only if the swing stayed below the threshold for the rest of the run
  if (last_exceed_t_ < last_t_) m.swing_settle_time_s = last_exceed_t_ < 0.0 ? 0.0 : last_exceed_t_;
  if (arrival_nominal_t_ >= 0.0) m.arrival_time_nominal_s = arrival_nominal_t_;
  if (arrival_reference_t_ >= 0.0) m.arrival_time_reference_s = arrival_reference_t_;
  m.arrival_lag_s = m.arrival_time_reference_s - m.arrival_time_nominal_s;
  return m;
}

}  // namespace slung
