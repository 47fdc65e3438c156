#include "slung/estimation/log_estimate.hpp"

#include <algorithm>
#include <cmath>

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

LogEstimate estimate_recorded_swing(const std::vector<RecordedImu>& samples,
                                    const SwingEstimatorParams& params,
                                    const LogEstimateOptions& options) {
  LogEstimate out;
  out.median_period = median_step(samples);
  SwingEstimator filter(params);
  filter.reset();
  out.rows.reserve(samples.size());
  const RecordedImu* last = nullptr;
  for (const RecordedImu& s : samples) {
    if (!finite(s)) {
      ++out.not_finite;
      continue;
    }
    bool gap = false;
    if (last) {
      const double dt = s.t - last->t;
      if (!(dt > 0.0)) {
        ++out.repeated_or_back;
        continue;
      }
      if (dt > options.max_step) {
        // predicted across on the last sample, in steps of at most the median period
        gap = true;
        ++out.gaps;
        out.longest_gap = std::max(out.longest_gap, dt);
        const double h = out.median_period > 0.0 ? std::min(out.median_period, options.max_step)
                                                 : options.max_step;
        double left = dt;
        while (left > h * (1.0 + 1e-9)) {
          filter.predict(last->specific_force_B, last->attitude_rpy, h);
          left -= h;
        }
        filter.update(s.specific_force_B, s.attitude_rpy, left);
      } else {
        filter.update(s.specific_force_B, s.attitude_rpy, dt);
      }
    } else {
      // the first sample: the filter starts hanging still, corrected by it once
      filter.update(s.specific_force_B, s.attitude_rpy,
                    out.median_period > 0.0 ? out.median_period : 0.01);
    }
    last = &s;
    LogEstimateRow r;
    r.t = s.t;
    r.load = filter.angles();
    r.sigma = filter.angle_sigma();
    r.length = filter.length();
    r.length_sigma = filter.length_sigma();
    r.load_mass = filter.load_mass();
    r.load_mass_sigma = filter.load_mass_sigma();
    r.after_gap = gap;
    out.rows.push_back(r);
  }
  out.restarts = filter.restarts();
  out.projected = filter.projected();
  return out;
}

}  // namespace slung
