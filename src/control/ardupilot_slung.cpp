#include "slung/control/ardupilot_slung.hpp"

#include <cmath>

#include "baseline_common.hpp"

namespace slung {

namespace {
constexpr double kOffsetTimeout = 3.0;  // [s] AC_PosControl drops stale offset targets
}

ArduPilotSlungLaw::ArduPilotSlungLaw(const SlungParams& model, const CascadeGains& gains,
                                     const ArduPilotSlungParams& params)
    : model_(model), params_(params), pid_(model, gains) {
  last_force_ = detail::hover_force(model_);
}

void ArduPilotSlungLaw::start(const ControllerInput& initial) {
  pid_.reset();
  p_off_.setZero();
  v_off_.setZero();
  p_fly_.setZero();
  v_fly_.setZero();
  a_fly_.setZero();
  a_L_.setZero();
  rest_.setZero();
  rest_valid_ = false;
  in_range_ = true;
  have_sample_ = false;
  last_sent_t_ = initial.t;
  next_sample_t_ = initial.t;
  last_sample_t_ = initial.t;
  last_force_ = detail::hover_force(model_);
}

ControlStatus ArduPilotSlungLaw::step(const ControllerInput& in, double dt, ControllerOutput& out) {
  if (!detail::valid_time_step(dt))
    return detail::hold(out, last_force_, ControlStatus::kInvalidTimeStep);
  if (!detail::valid_input(in) || !in.payload_p_N.allFinite() || !in.payload_v_N.allFinite())
    return detail::hold(out, last_force_, ControlStatus::kInvalidInput);
  const Vec3 p = in.eta.head<3>();
  const Vec3 v = in.nu.head<3>();

  // a payload position message at payload_rate (computed into locals: the law's state
  // changes only when the step succeeds)
  const double period = 1.0 / params_.payload_rate;
  Vec3 a_L = a_L_, rest = rest_, last_v_L = last_v_L_;
  bool rest_valid = rest_valid_, in_range = in_range_, have_sample = have_sample_;
  double last_sample_t = last_sample_t_, next_sample_t = next_sample_t_;
  if (in.t + 1e-9 >= next_sample_t) {
    const Vec3& v_L = in.payload_v_N;
    const Vec3 offset = in.payload_p_N - p;
    if (have_sample) {
      const double h = in.t - last_sample_t;
      a_L = (v_L - last_v_L) / h;
      const double rc = params_.rest_offset_tc / (2.0 * M_PI);
      rest += (offset - rest) * (h / (h + rc));
    } else {
      rest = offset;  // the script's first call resets the filter to the sample
    }
    rest_valid =
        have_sample && v_L.head<2>().norm() <= 1.0 && rest.head<2>().norm() <= params_.dist_max;
    // beyond dist_max the script sends nothing until the next sample shows it back in range
    in_range = params_.dist_max <= 0.0 || offset.head<2>().norm() <= params_.dist_max;
    last_v_L = v_L;
    last_sample_t = in.t;
    have_sample = true;
    next_sample_t += period * std::max(1.0, std::floor((in.t - next_sample_t) / period) + 1.0);
  }

  // the script's velocity offset, integrated into the position offset; AC_PosControl drops
  // offset targets not refreshed for 3 s
  Vec3 v_off = v_off_, p_off = p_off_;
  double last_sent_t = last_sent_t_;
  if (in_range) {
    const Vec3 r_off = rest_valid ? Vec3(rest.x(), rest.y(), 0.0) : Vec3::Zero();
    v_off = -params_.vel_p * Vec3(a_L.x(), a_L.y(), 0.0) - params_.wp_pos_p * (p_off + r_off);
    v_off.z() = 0.0;
    last_sent_t = in.t;
  } else if (in.t - last_sent_t > kOffsetTimeout) {
    v_off.setZero();
    p_off.setZero();
  }
  const Vec3 p_off_next = p_off + v_off * dt;

  // AC_PosControl's shaping of the flown offset toward the target's position and velocity:
  // a critically damped kinematic follower (velocity gain k = j / a, position gain k^2 / 4),
  // acceleration and jerk limited
  const double a_max = params_.shaping_accel, j_max = params_.shaping_jerk;
  const double k = j_max / a_max;
  const Vec3 a_want = saturate_norm(k * (v_off - v_fly_) + 0.25 * k * k * (p_off - p_fly_), a_max);
  const Vec3 a_next = a_fly_ + saturate_norm(a_want - a_fly_, j_max * dt);
  const Vec3 v_next = v_fly_ + a_next * dt;
  const Vec3 p_next = p_fly_ + v_next * dt;

  Vec3 f;
  if (!a_L.allFinite() || !rest.allFinite() || !p_next.allFinite() ||
      !pid_.update(p, v, in.reference.r + p_fly_, in.reference.dr + v_fly_,
                   in.reference.ddr + a_fly_, dt, f))
    return detail::hold(out, last_force_, ControlStatus::kNumericalFailure);
  a_L_ = a_L;
  rest_ = rest;
  last_v_L_ = last_v_L;
  rest_valid_ = rest_valid;
  in_range_ = in_range;
  have_sample_ = have_sample;
  last_sample_t_ = last_sample_t;
  next_sample_t_ = next_sample_t;
  v_off_ = v_off;
  p_off_ = p_off_next;
  last_sent_t_ = last_sent_t;
  a_fly_ = a_next;
  v_fly_ = v_next;
  p_fly_ = p_next;
  return detail::accept(in, f, pid_.wind_estimate(), last_force_, out);
}

}  // namespace slung
