#include "slung/estimation/log_estimate.hpp"

#include <Eigen/Cholesky>
#include <algorithm>
#include <cmath>
#include <limits>

namespace slung {

namespace {
double median_step(const std::vector<RecordedImu>& s) {
  std::vector<double> d;
  for (std::size_t i = 1; i < s.size(); ++i) {
    const double dt = s[i].t - s[i - 1].t;
    if (std::isfinite(dt) && dt > 0.0) d.push_back(dt);
  }
  if (d.empty()) return 0.0;
  std::nth_element(d.begin(), d.begin() + static_cast<std::ptrdiff_t>(d.size() / 2), d.end());
  return d[d.size() / 2];
}

bool finite(const RecordedImu& s) {
  return std::isfinite(s.t) && s.specific_force_B.allFinite() && s.attitude_rpy.allFinite();
}
}  // namespace

namespace {
// one filter step as the smoother needs it: the posterior, and the prediction that led to it
struct SmootherStep {
  SwingState x_post, x_pred;
  SwingCovariance P_post, P_pred, F;
  bool restarted = false;  // the step started the swing again: nothing is smoothed across it
};

// a break: the step restarted the filter, or did not run (its prediction is not this step's)
void record(std::vector<SmootherStep>& steps, const SwingEstimator& f, bool brk) {
  steps.push_back(SmootherStep{f.state(), f.predicted_state(), f.covariance(),
                               f.predicted_covariance(), f.step_jacobian(), brk});
}

// Rauch-Tung-Striebel over the recorded steps, on the states with a spread (the cable and
// payload only while identified): x_k|N = x_k|k + C (x_k+1|N - x_k+1|k),
// C = P_k|k F' P_k+1|k^-1, P_k|N = P_k|k + C (P_k+1|N - P_k+1|k) C'
template <int N>
void smooth_block(std::vector<SmootherStep>& steps) {
  using Mat = Eigen::Matrix<double, N, N>;
  using Vec = Eigen::Matrix<double, N, 1>;
  for (std::size_t k = steps.size() - 1; k-- > 0;) {
    SmootherStep& here = steps[k];
    const SmootherStep& next = steps[k + 1];
    if (next.restarted) continue;  // the posterior of k stays as filtered
    const Mat Pp = next.P_pred.template topLeftCorner<N, N>();
    const Mat FP =
        next.F.template topLeftCorner<N, N>() * here.P_post.template topLeftCorner<N, N>();
    const Eigen::LDLT<Mat> ldlt(Pp);
    if (ldlt.info() != Eigen::Success) continue;
    const Mat C = ldlt.solve(FP).transpose();
    if (!C.allFinite()) continue;
    const Vec dx = C * (next.x_post.template head<N>() - next.x_pred.template head<N>());
    const Mat dP =
        C *
        (next.P_post.template topLeftCorner<N, N>() - next.P_pred.template topLeftCorner<N, N>()) *
        C.transpose();
    if (!dx.allFinite() || !dP.allFinite()) continue;
    here.x_post.template head<N>() += dx;
    here.P_post.template topLeftCorner<N, N>() += dP;
  }
}

void smooth(std::vector<SmootherStep>& steps, bool identify) {
  if (steps.empty()) return;
  if (identify)
    smooth_block<kSwingStates>(steps);
  else
    smooth_block<6>(steps);
}

LogEstimateRow row_of(double t, const SwingState& x, const SwingCovariance& P, double vehicle_mass,
                      bool gap) {
  LogEstimateRow r;
  r.t = t;
  r.load = SwingEstimator::angles_of(x);
  r.sigma = SwingEstimator::angle_sigma_of(x, P);
  r.length = x(6);
  r.length_sigma = std::sqrt(std::max(P(6, 6), 0.0));
  r.load_mass = x(7) * vehicle_mass;
  r.load_mass_sigma = std::sqrt(std::max(P(7, 7), 0.0)) * vehicle_mass;
  r.after_gap = gap;
  return r;
}
}  // namespace

LogEstimate estimate_recorded_swing(const std::vector<RecordedImu>& samples,
                                    const SwingEstimatorParams& params,
                                    const LogEstimateOptions& options) {
  LogEstimate out;
  out.median_period = median_step(samples);
  SwingEstimator filter(params);
  filter.reset();
  out.rows.reserve(samples.size());
  std::vector<SmootherStep> steps;
  if (options.smooth) steps.reserve(samples.size() + 16);  // (gaps add a few more)
  std::vector<std::size_t> step_of_row;  // the smoother step each row's sample ended
  // the filter's counts from before a long gap's fresh start
  std::size_t restarts_before = 0, projected_before = 0, quasi_static_before = 0;
  bool restarted = false;  // the filter restarted within this sample's steps
  auto call = [&](bool correct, const Vec3& f, const Vec3& rpy, double dt, double thrust) {
    const std::size_t restarts = filter.restarts(), skipped = filter.skipped();
    // the commanded thrust [N], where known (0: not used)
    const double k = options.thrust_coefficient;
    const double thrust_N =
        k > 0.0 && std::isfinite(thrust) && thrust > 0.0 && thrust <= 1.0 ? k * thrust : 0.0;
    if (correct)
      filter.update(f, rpy, dt, thrust_N);
    else
      filter.predict(f, rpy, dt);
    restarted |= filter.restarts() != restarts;
    if (options.smooth)
      record(steps, filter, filter.restarts() != restarts || filter.skipped() != skipped);
  };
  const RecordedImu* last = nullptr;
  for (std::size_t i = 0; i < samples.size(); ++i) {
    const RecordedImu& s = samples[i];
    if (!finite(s)) {
      ++out.not_finite;
      continue;
    }
    double dt = last ? s.t - last->t : 0.0;
    if (last && !(dt > 0.0)) {
      ++out.repeated_or_back;
      continue;
    }
    if (last && dt > options.max_gap) {
      // a stamp far ahead that the next one comes back from is a bad stamp; else the log
      // resumes after a long gap, and the filter starts again there (hanging still)
      std::size_t j = i + 1;
      while (j < samples.size() && !finite(samples[j])) ++j;
      if (j < samples.size() && samples[j].t < s.t && samples[j].t > last->t) {
        ++out.stamp_outliers;
        continue;
      }
      ++out.long_gaps;
      out.longest_gap = std::max(out.longest_gap, dt);
      restarts_before += filter.restarts();
      projected_before += filter.projected();
      quasi_static_before += filter.quasi_static_restarts();
      filter.reset();
      last = nullptr;
      dt = 0.0;
    }
    if (params.drag_area > 0.0) {
      if (s.has_velocity)
        filter.set_velocity(s.v_N);
      else
        filter.set_velocity(Vec3::Constant(std::numeric_limits<double>::quiet_NaN()));  // forget
    }
    bool gap = false;
    restarted = false;
    if (!last) {
      // the first sample (or the first after a long gap): the filter starts hanging still,
      // corrected by it once
      call(true, s.specific_force_B, s.attitude_rpy,
           out.median_period > 0.0 ? std::min(out.median_period, 0.5) : 0.01, s.thrust);
      gap = !out.rows.empty();
    } else if (dt > options.max_step) {
      // predicted across on the last sample, in steps of at most the median period
      gap = true;
      ++out.gaps;
      out.longest_gap = std::max(out.longest_gap, dt);
      const double h = out.median_period > 0.0 ? std::min(out.median_period, options.max_step)
                                               : options.max_step;
      double left = dt;
      while (left > h * (1.0 + 1e-9)) {
        call(false, last->specific_force_B, last->attitude_rpy, h, last->thrust);
        left -= h;
      }
      call(true, s.specific_force_B, s.attitude_rpy, left, s.thrust);
    } else {
      call(true, s.specific_force_B, s.attitude_rpy, dt, s.thrust);
    }
    last = &s;
    LogEstimateRow r = row_of(s.t, filter.state(), filter.covariance(), params.vehicle_mass, gap);
    r.sigma = filter.angle_sigma();
    r.length_sigma = filter.length_sigma();
    r.load_mass_sigma = filter.load_mass_sigma();
    r.restarted = restarted;
    if (restarted) out.restart_times.push_back(s.t);
    out.rows.push_back(r);
    if (options.smooth) step_of_row.push_back(steps.size() - 1);
  }
  out.restarts = restarts_before + filter.restarts();
  out.projected = projected_before + filter.projected();
  out.quasi_static_restarts = quasi_static_before + filter.quasi_static_restarts();
  out.accel_sigma = filter.accel_sigma();
  if (options.smooth) {
    smooth(steps, params.identify);
    out.smoothed.reserve(out.rows.size());
    for (std::size_t i = 0; i < out.rows.size(); ++i) {
      const SmootherStep& st = steps[step_of_row[i]];
      out.smoothed.push_back(
          row_of(out.rows[i].t, st.x_post, st.P_post, params.vehicle_mass, out.rows[i].after_gap));
      out.smoothed.back().restarted = out.rows[i].restarted;
    }
  }
  return out;
}

}  // namespace slung
