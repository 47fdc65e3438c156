#include "slung/analysis/metrics.hpp"

#include <algorithm>
#include <cmath>
#include <cstring>
#include <numbers>

#include "slung/core/math.hpp"
#include "slung/model/params.hpp"

namespace slung {

const char* to_string(RunStatus status) {
  switch (status) {
    case RunStatus::kCompleted:
      return "completed";
    case RunStatus::kDiverged:
      return "diverged";
    case RunStatus::kFaulted:
      return "faulted";
    case RunStatus::kStopped:
      return "stopped";
    case RunStatus::kUnstable:
      return "unstable";
    case RunStatus::kSwingExceeded:
      return "swing_exceeded";
    case RunStatus::kSaturated:
      return "saturated";
  }
  return "unknown";
}

namespace {

#define SLUNG_METRIC(member, heading, unit, description, campaign)                             \
  MetricInfo {                                                                                 \
#member, heading, unit, description,                                                       \
        [](const RunMetrics& m) { return m.member; }, [](RunMetrics & m,                       \
                                                         double v) { m.member = v; }, campaign \
  }

constexpr MetricInfo kMetrics[] = {
    SLUNG_METRIC(tracking_error_mean_m, "err_mean_m", "m", "mean of |p - r| over the run", true),
    SLUNG_METRIC(tracking_error_max_m, "err_max_m", "m", "max of |p - r|", true),
    SLUNG_METRIC(tracking_error_rms_m, "err_rms_m", "m", "RMS of |p - r|", true),
    SLUNG_METRIC(final_position_error_m, "final_m", "m", "|p(T) - last waypoint|", true),
    SLUNG_METRIC(swing_peak_deg, "swing_pk", "deg", "max swing angle from the vertical", true),
    SLUNG_METRIC(swing_rms_deg, "swing_rms", "deg", "RMS swing angle over the run", true),
    SLUNG_METRIC(wind_estimate_error_N, "w_err_N", "N", "|w - w_hat| at the end", true),
    SLUNG_METRIC(swing_residual_rms_deg, "resid_rms", "deg",
                 "RMS swing in the residual window (analysis.residual_window)", true),
    SLUNG_METRIC(swing_residual_max_deg, "resid_max", "deg", "max swing in the residual window",
                 true),
    SLUNG_METRIC(swing_settle_time_s, "settle_s", "s",
                 "time after which the swing stays below analysis.settle_threshold", true),
    SLUNG_METRIC(reference_speed_peak_mps, "v_ref_pk", "m/s",
                 "peak |dr| of the reference given to the controller", true),
    SLUNG_METRIC(arrival_time_nominal_s, "t_arr_nom", "s",
                 "first time the nominal reference is within arrival_tolerance of the goal", false),
    SLUNG_METRIC(arrival_time_reference_s, "t_arr_ref", "s",
                 "first time the controller's reference is within arrival_tolerance of the goal",
                 false),
    SLUNG_METRIC(arrival_lag_s, "lag_s", "s",
                 "arrival of the controller's reference after the nominal one", true),
    SLUNG_METRIC(nominal_error_mean_m, "nom_err_m", "m",
                 "mean of |p - r_nominal|: tracking of the unshaped reference", true),
    SLUNG_METRIC(nominal_error_max_m, "nom_max_m", "m", "max of |p - r_nominal|", true),
    SLUNG_METRIC(load_error_mean_m, "load_err_m", "m",
                 "mean of |p_L - (r_nominal + L e3)|: the load's tracking", true),
    SLUNG_METRIC(load_error_max_m, "load_max_m", "m", "max of |p_L - (r_nominal + L e3)|", true),
    SLUNG_METRIC(time_to_goal_s, "t_goal_s", "s",
                 "time after which the UAV stays within 0.5 m of the last waypoint", true),
    SLUNG_METRIC(oscillation_rms_deg, "osc_rms", "deg",
                 "RMS of the load angles about their mean in the residual window", true),
    SLUNG_METRIC(swing_deflection_deg, "deflect", "deg",
                 "steady deflection: the angle of the mean load angles in the residual window",
                 true),
    SLUNG_METRIC(swing_band_amplitude_deg, "osc_band", "deg",
                 "peak amplitude of the load angles' spectrum about their mean over 0.5-2.5 "
                 "sqrt(g/L), residual window",
                 true),
    SLUNG_METRIC(swing_band_frequency_rad_s, "w_band", "rad/s", "frequency of that spectral peak",
                 true),
    SLUNG_METRIC(oscillation_slow_rms_deg, "osc_slow", "deg",
                 "the part of osc_rms below 0.5 sqrt(g/L) (Hann-windowed DFT bins): at hover "
                 "the drag deflection's slow wander in gusts, on a route also the route's slow "
                 "swing; residual window",
                 true),
    SLUNG_METRIC(tilt_rms_deg, "tilt_rms", "deg", "RMS tilt of the attitude set-point", true),
    SLUNG_METRIC(tilt_max_deg, "tilt_max", "deg", "max tilt of the attitude set-point", true),
    SLUNG_METRIC(thrust_dev_rms_pct, "thr_dev_%", "%",
                 "RMS of the thrust's deviation from the hover thrust, in % of it", true),
    SLUNG_METRIC(saturation_time_s, "sat_s", "s",
                 "time with the set-point at its tilt or thrust limit", true),
    SLUNG_METRIC(estimate_error_rms_deg, "est_rms", "deg",
                 "the swing estimator's load-angle error after the first 5 s, RMS over phi_L "
                 "and theta_L (NaN without the estimator)",
                 true),
    SLUNG_METRIC(estimate_error_max_deg, "est_max", "deg",
                 "the swing estimator's largest load-angle error after the first 5 s", true),
    // the growth is shown for any run: it is why a run is unstable
    MetricInfo{"swing_growth_rate_1ps", "growth_1ps", "1/s",
               "growth rate of the swing's RMS over windows of two swing periods after the "
               "arrival, from the smallest window on (analysis.growth_factor)",
               [](const RunMetrics& m) { return m.swing_growth_rate_1ps; },
               [](RunMetrics& m, double v) { m.swing_growth_rate_1ps = v; }, true, false},
    MetricInfo{"swing_growth_factor", "growth_x", "-",
               "the growth that rate gives over its windows' span",
               [](const RunMetrics& m) { return m.swing_growth_factor; },
               [](RunMetrics& m, double v) { m.swing_growth_factor = v; }, true, false},
    MetricInfo{"controller_faults", "faults", "-", "control steps with a fault status",
               [](const RunMetrics& m) { return static_cast<double>(m.controller_faults); },
               [](RunMetrics& m, double v) {
                 m.controller_faults = v >= 0.0 && v < 1e18 ? static_cast<std::size_t>(v) : 0;
               },
               true, false},
    MetricInfo{"estimator_restarts", "est_restarts", "-",
               "the swing estimator's restarts (each from the quasi-static cable direction where "
               "it lies within 60 deg of the vertical; 0 without the estimator)",
               [](const RunMetrics& m) { return static_cast<double>(m.estimator_restarts); },
               [](RunMetrics& m, double v) {
                 m.estimator_restarts = v >= 0.0 && v < 1e18 ? static_cast<std::size_t>(v) : 0;
               },
               true, false},
    MetricInfo{"samples", "samples", "-", "control steps in the log",
               [](const RunMetrics& m) { return static_cast<double>(m.samples); },
               [](RunMetrics& m, double v) {
                 m.samples = v >= 0.0 && v < 1e18 ? static_cast<std::size_t>(v) : 0;
               },
               false, false},
    MetricInfo{"wall_time_s", "wall_s", "s", "time spent computing the run",
               [](const RunMetrics& m) { return m.wall_time_s; },
               [](RunMetrics& m, double v) { m.wall_time_s = v; }, false, false},
    MetricInfo{"realtime_factor", "x_realtime", "-", "simulated time / wall time",
               [](const RunMetrics& m) { return m.realtime_factor; },
               [](RunMetrics& m, double v) { m.realtime_factor = v; }, false, false},
};

#undef SLUNG_METRIC

constexpr double kDeparted = 0.05;  // [m/s] nominal reference speed that counts as moving

}  // namespace

std::span<const MetricInfo> metric_table() { return kMetrics; }

const MetricInfo* find_metric(const char* name) {
  for (const MetricInfo& m : kMetrics)
    if (std::strcmp(m.name, name) == 0) return &m;
  return nullptr;
}

const char* divergence_of(const StepRecord& r, const DivergenceLimits& limits) {
  if (!r.plant.p_N.allFinite() || !r.plant.v_N.allFinite() || !r.plant.n_N.allFinite() ||
      !r.plant.n_dot_N.allFinite())
    return "a non-finite state";
  if (!r.control.force_N.allFinite() || !r.reference.r.allFinite()) return "a non-finite command";
  if (!((r.plant.p_N - r.reference.r).norm() <= limits.tracking_error_m))
    return "the tracking error beyond analysis.max_tracking_error";
  if (!(swing_angle(r.plant) * kRadToDeg <= limits.swing_deg))
    return "the swing beyond analysis.max_swing_deg";
  if (!(r.control.wind_estimate_N.norm() <= limits.wind_estimate))
    return "the wind estimate beyond analysis.max_wind_estimate (runaway)";
  return nullptr;
}

MetricsAccumulator::MetricsAccumulator(const AnalysisConfig& a)
    : goal_(a.goal_N),
      last_index_(a.waypoint_count > 0 ? a.waypoint_count - 1 : 0),
      analysis_(a.params),
      wind_N_(a.mean_wind_force_N),
      length_(a.cable_length),
      hover_force_(a.hover_force > 0.0 ? a.hover_force : 1.0),
      window_dt_(a.control_period),
      gravity_(a.gravity > 0.0 ? a.gravity : 9.81) {
  growth_length_ =
      2.0 * 2.0 * std::numbers::pi / pendulum_frequency(gravity_, std::max(length_, 1e-6));
}

double MetricsAccumulator::GrowthWindow::rms() const {
  if (!(n > 0.0)) return 0.0;
  const double vp = std::max(0.0, phi2 / n - (phi / n) * (phi / n));
  const double vt = std::max(0.0, theta2 / n - (theta / n) * (theta / n));
  return std::sqrt(vp + vt);
}

namespace {

// |sum_k x_k e^{-i w k dt}| by Goertzel's recurrence over the first n samples; with hann,
// of x_k w_k, w_k = (1 - cos(2 pi k / n)) / 2 the periodic Hann window
template <class Samples>
double dft_magnitude(const Samples& x, std::size_t n, int axis, double mean, double w, double dt,
                     bool hann = false) {
  const double c = 2.0 * std::cos(w * dt);
  const double step = 2.0 * std::numbers::pi / static_cast<double>(n);
  double s1 = 0.0, s2 = 0.0;
  for (std::size_t k = 0; k < n; ++k) {
    const double win = hann ? 0.5 * (1.0 - std::cos(step * static_cast<double>(k))) : 1.0;
    const double s0 = win * (x[k](axis) - mean) + c * s1 - s2;
    s2 = s1;
    s1 = s0;
  }
  const double re = s1 - 0.5 * c * s2, im = std::sin(w * dt) * s2;
  return std::hypot(re, im);
}

}  // namespace

void MetricsAccumulator::add(const StepRecord& rec) {
  const double err = (rec.plant.p_N - rec.reference.r).norm();
  const double swing = swing_angle(rec.plant) * kRadToDeg;
  const double t = rec.t;
  ++n_;
  err_sum_ += err;
  err_sq_ += err * err;
  err_max_ = std::max(err_max_, err);
  swing_sq_ += swing * swing;
  swing_max_ = std::max(swing_max_, swing);
  if (swing > analysis_.swing_exceeded_deg && !(swing_exceeded_t_ >= 0.0)) swing_exceeded_t_ = t;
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
    const LoadAngles a = load_angles(rec.plant);
    osc_phi_ += a.phi;
    osc_phi2_ += a.phi * a.phi;
    osc_theta_ += a.theta;
    osc_theta2_ += a.theta * a.theta;
    pending_ += Vec2(a.phi, a.theta);
    if (++pending_n_ == stride_) {
      if (window_n_ == kWindow) {
        for (std::size_t i = 0; i < kWindow / 2; ++i)
          window_[i] = 0.5 * (window_[2 * i] + window_[2 * i + 1]);
        window_n_ = kWindow / 2;
        stride_ *= 2;
        // what is pending was summed at the old stride: it now fills half a sample
        pending_n_ = stride_ / 2;
      } else {
        window_[window_n_++] = pending_ / static_cast<double>(stride_);
        pending_.setZero();
        pending_n_ = 0;
      }
    }
  }

  // the swing's growth after the arrival, window by window
  if (arrival_nominal_t_ >= 0.0) {
    if (growth_start_ < 0.0) growth_start_ = t;
    const LoadAngles a = load_angles(rec.plant);
    GrowthWindow& w = growth_open_;
    w.n += 1.0;
    w.phi += a.phi;
    w.phi2 += a.phi * a.phi;
    w.theta += a.theta;
    w.theta2 += a.theta * a.theta;
    if (t - growth_start_ >= growth_length_ - 1e-9) {
      if (growth_n_ == kGrowthWindows) {
        // full: neighbours merge into windows twice as long, and the one closing now stays
        // open for as long again, so that every window keeps one length
        for (std::size_t i = 0; i < kGrowthWindows / 2; ++i) {
          const GrowthWindow &x = growth_[2 * i], &y = growth_[2 * i + 1];
          growth_[i] = {0.5 * (x.t_mid + y.t_mid), x.n + y.n,         x.phi + y.phi,
                        x.phi2 + y.phi2,           x.theta + y.theta, x.theta2 + y.theta2};
        }
        growth_n_ = kGrowthWindows / 2;
        growth_length_ *= 2.0;
      } else {
        w.t_mid = growth_start_ + 0.5 * (t - growth_start_);
        growth_[growth_n_++] = w;
        w = GrowthWindow{};
        growth_start_ = t + window_dt_;  // the next record opens the next window
      }
    }
  }

  // the benchmark's measures
  const double nom = (rec.plant.p_N - rec.nominal.r).norm();
  const Vec3 load_ref = rec.nominal.r + length_ * Vec3::UnitZ();
  const double load_err = (rec.plant.p_N + length_ * rec.plant.n_N - load_ref).norm();
  nom_sum_ += nom;
  nom_max_ = std::max(nom_max_, nom);
  load_sum_ += load_err;
  load_max_ = std::max(load_max_, load_err);
  if (!((rec.plant.p_N - goal_).norm() <= 0.5)) {
    outside_goal_t_ = t;
    ever_outside_ = true;
  }
  const double tilt =
      std::acos(std::clamp(std::cos(rec.attitude.roll) * std::cos(rec.attitude.pitch), -1.0, 1.0)) *
      kRadToDeg;
  tilt_sq_ += tilt * tilt;
  tilt_max_ = std::max(tilt_max_, tilt);
  estimator_restarts_ = std::max(estimator_restarts_, rec.estimate.restarts);
  // the swing estimator against the truth (it reports a spread only when it runs)
  if (rec.has_truth && rec.estimate.sigma.x() > 0.0 && rec.t >= 5.0 - 1e-9) {
    const LoadAngles truth = load_angles(rec.plant);
    const double ep = (rec.estimate.load.phi - truth.phi) * kRadToDeg;
    const double et = (rec.estimate.load.theta - truth.theta) * kRadToDeg;
    estimate_sq_ += 0.5 * (ep * ep + et * et);
    // written so that a NaN error shows as NaN
    const double worst = std::max(std::abs(ep), std::abs(et));
    estimate_max_ = std::isnan(worst) ? worst : std::max(estimate_max_, worst);
    ++estimate_n_;
  }
  const double thrust = 100.0 * (rec.attitude.thrust_force - hover_force_) / hover_force_;
  thrust_sq_ += thrust * thrust;
  if (n_ > 1 && (rec.attitude.tilt_limited || rec.attitude.thrust_limited)) {
    saturated_ += t - prev_t_;
    if (saturated_ > analysis_.saturated_time_s && !(saturated_t_ >= 0.0)) saturated_t_ = t;
  }
  prev_t_ = t;

  if (rec.control.status != ControlStatus::kOk &&
      rec.control.status != ControlStatus::kForceLimited)
    ++faults_;
  last_p_ = rec.plant.p_N;
  last_w_hat_ = rec.control.wind_estimate_N;
}

RunMetrics MetricsAccumulator::finish() const {
  RunMetrics m;
  m.samples = n_;
  m.controller_faults = faults_;
  m.estimator_restarts = estimator_restarts_;
  if (n_ == 0) return m;
  const double n = static_cast<double>(n_);
  m.tracking_error_mean_m = err_sum_ / n;
  m.tracking_error_rms_m = std::sqrt(err_sq_ / n);
  m.tracking_error_max_m = err_max_;
  m.swing_peak_deg = swing_max_;
  m.swing_rms_deg = std::sqrt(swing_sq_ / n);
  m.final_position_error_m = (last_p_ - goal_).norm();
  m.wind_estimate_error_N = (wind_N_ - last_w_hat_).norm();
  m.reference_speed_peak_mps = speed_peak_;
  if (residual_n_ > 0) {
    const double k = static_cast<double>(residual_n_);
    m.swing_residual_rms_deg = std::sqrt(residual_sq_ / k);
    m.swing_residual_max_deg = residual_max_;
  }
  // settled only if the swing stayed below the threshold for the rest of the run
  if (last_exceed_t_ < last_t_) m.swing_settle_time_s = last_exceed_t_ < 0.0 ? 0.0 : last_exceed_t_;
  m.nominal_error_mean_m = nom_sum_ / n;
  m.nominal_error_max_m = nom_max_;
  m.load_error_mean_m = load_sum_ / n;
  m.load_error_max_m = load_max_;
  if (!ever_outside_)
    m.time_to_goal_s = 0.0;
  else if (outside_goal_t_ < last_t_)
    m.time_to_goal_s = outside_goal_t_;
  if (residual_n_ > 0) {
    const double k = static_cast<double>(residual_n_);
    const double var = std::max(0.0, osc_phi2_ / k - (osc_phi_ / k) * (osc_phi_ / k)) +
                       std::max(0.0, osc_theta2_ / k - (osc_theta_ / k) * (osc_theta_ / k));
    m.oscillation_rms_deg = std::sqrt(var) * kRadToDeg;
    const double mp = osc_phi_ / k, mt = osc_theta_ / k;
    m.swing_deflection_deg = std::hypot(mp, mt) * kRadToDeg;
    // the amplitude spectrum 2 |X(w)| / N of the angles about their mean over the swing band
    // 0.5-2.5 sqrt(g/L): a grid at a quarter of the DFT's bin 2 pi / (N dt), then a
    // golden-section search about the best grid point, so the peak is read at its own
    // frequency (no grid loss)
    const std::size_t N = window_n_;
    if (N >= 8 && window_dt_ > 0.0) {
      Vec2 mean = Vec2::Zero();
      for (std::size_t i = 0; i < N; ++i) mean += window_[i];
      mean /= static_cast<double>(N);
      const double dt = window_dt_ * static_cast<double>(stride_);
      auto amplitude = [&](double w) {
        return 2.0 *
               std::hypot(dft_magnitude(window_, N, 0, mean(0), w, dt),
                          dft_magnitude(window_, N, 1, mean(1), w, dt)) /
               static_cast<double>(N);
      };
      const double w_p = pendulum_frequency(gravity_, length_);
      const double lo = 0.5 * w_p, hi = std::min(2.5 * w_p, 0.9 * std::numbers::pi / dt);
      const double step = 0.25 * 2.0 * std::numbers::pi / (static_cast<double>(N) * dt);
      double best_w = lo, best = -1.0;
      for (double w = lo; w <= hi + 1e-12; w += step) {
        const double amp = amplitude(w);
        if (amp > best) {
          best = amp;
          best_w = w;
        }
      }
      double a = std::max(lo, best_w - step), b = std::min(hi, best_w + step);
      const double g = 0.5 * (std::sqrt(5.0) - 1.0);
      double c = b - g * (b - a), d = a + g * (b - a);
      double fc = amplitude(c), fd = amplitude(d);
      for (int it = 0; it < 30; ++it) {
        if (fc > fd) {
          b = d;
          d = c;
          fd = fc;
          c = b - g * (b - a);
          fc = amplitude(c);
        } else {
          a = c;
          c = d;
          fc = fd;
          d = a + g * (b - a);
          fd = amplitude(d);
        }
      }
      const double w_star = 0.5 * (a + b);
      const double peak = amplitude(w_star);
      if (peak >= best) {
        best = peak;
        best_w = w_star;
      }
      // nothing read (a band above the samples' Nyquist frequency, or a window holding a
      // non-finite angle): not defined
      if (best >= 0.0 && lo < hi) {
        m.swing_band_amplitude_deg = best * kRadToDeg;
        m.swing_band_frequency_rad_s = best_w;
        // the bins below the band, of the angles under a Hann window (so that the swing's
        // sidelobes stay out of them: 0.1 % of its power two bins away, against several %
        // with none): variance 16 / (3 N^2) sum |X_k|^2 over 0 < w_k < lo (Parseval with
        // the window's mean square 3/8; a sine on a bin reads its own variance A^2 / 2)
        const double bin = 2.0 * std::numbers::pi / (static_cast<double>(N) * dt);
        double slow = 0.0;
        for (std::size_t q = 1; static_cast<double>(q) * bin < lo && 2 * q < N; ++q) {
          const double w_q = static_cast<double>(q) * bin;
          const double x = dft_magnitude(window_, N, 0, mean(0), w_q, dt, true);
          const double y = dft_magnitude(window_, N, 1, mean(1), w_q, dt, true);
          slow += x * x + y * y;
        }
        m.oscillation_slow_rms_deg =
            std::sqrt(16.0 / 3.0 * slow) / static_cast<double>(N) * kRadToDeg;
      }
    }
  }
  m.tilt_rms_deg = std::sqrt(tilt_sq_ / n);
  m.tilt_max_deg = tilt_max_;
  m.thrust_dev_rms_pct = std::sqrt(thrust_sq_ / n);
  m.saturation_time_s = saturated_;
  m.swing_exceeded = swing_max_ > analysis_.swing_exceeded_deg;
  m.saturated_too_long = saturated_ > analysis_.saturated_time_s;
  constexpr double kNever = std::numeric_limits<double>::quiet_NaN();
  m.swing_exceeded_at_s = swing_exceeded_t_ >= 0.0 ? swing_exceeded_t_ : kNever;
  m.saturated_at_s = saturated_t_ >= 0.0 ? saturated_t_ : kNever;
  if (estimate_n_ > 0) {
    m.estimate_error_rms_deg = std::sqrt(estimate_sq_ / static_cast<double>(estimate_n_));
    m.estimate_error_max_deg = estimate_max_;
  }
  if (arrival_nominal_t_ >= 0.0) m.arrival_time_nominal_s = arrival_nominal_t_;
  if (arrival_reference_t_ >= 0.0) m.arrival_time_reference_s = arrival_reference_t_;
  m.arrival_lag_s = m.arrival_time_reference_s - m.arrival_time_nominal_s;
  growth(m);
  return m;
}

void MetricsAccumulator::growth(RunMetrics& m) const {
  const std::size_t n = growth_n_;
  if (n < 3) return;
  // least squares of ln(rms) on t over the windows [i, j]: rate, growth over the span, R^2
  struct Fit {
    double rate = 0.0, factor = 1.0, r2 = 0.0;
    bool ok = false;
  };
  auto fit = [&](std::size_t i, std::size_t j) {
    Fit f;
    double st = 0.0, sy = 0.0, stt = 0.0, sty = 0.0, syy = 0.0;
    const double k = static_cast<double>(j - i + 1);
    for (std::size_t q = i; q <= j; ++q) {
      const double x = growth_[q].t_mid - growth_[i].t_mid;
      const double y = std::log(std::max(growth_[q].rms(), 1e-12));
      st += x;
      sy += y;
      stt += x * x;
      sty += x * y;
      syy += y * y;
    }
    const double vx = stt - st * st / k, vy = syy - sy * sy / k, cxy = sty - st * sy / k;
    if (!(vx > 0.0) || !std::isfinite(cxy)) return f;
    f.rate = cxy / vx;
    f.factor = std::exp(f.rate * (growth_[j].t_mid - growth_[i].t_mid));
    f.r2 = vy > 0.0 ? cxy * cxy / (vx * vy) : 0.0;
    f.ok = true;
    return f;
  };
  // the growth: from the smallest window to the first after it within 90 % of the largest
  // after it (so that a swing growing into a limit cycle is read over its growth)
  std::size_t lo = 0;
  for (std::size_t i = 1; i < n; ++i)
    if (growth_[i].rms() < growth_[lo].rms()) lo = i;
  double peak = 0.0;
  for (std::size_t i = lo; i < n; ++i) peak = std::max(peak, growth_[i].rms());
  std::size_t hi = lo;
  while (hi < n - 1 && growth_[hi].rms() < 0.9 * peak) ++hi;
  const std::size_t windows = hi - lo + 1;
  // a segment too short to fit: the trend over every window after the arrival
  const Fit f = windows >= 3 ? fit(lo, hi) : fit(0, n - 1);
  if (!f.ok) return;
  m.swing_growth_rate_1ps = f.rate;
  m.swing_growth_factor = f.factor;
  m.swing_growing = windows >= 6 && f.rate > 0.0 && f.factor >= analysis_.growth_factor &&
                    f.r2 >= 0.85 && growth_[hi].rms() * kRadToDeg >= analysis_.growth_floor_deg;
  if (m.swing_growing) m.swing_growing_at_s = growth_[hi].t_mid + 0.5 * growth_length_;
}

}  // namespace slung
