#include "slung/control/ardupilot_slung.hpp"

#include <cmath>

#include "baseline_common.hpp"

namespace slung {

ArduPilotSlungLaw::ArduPilotSlungLaw(const SlungParams& model, const CascadeGains& gains,
                                     const ArduPilotSlungParams& params)
    : model_(model), params_(params), pid_(model, gains) {
  last_force_ = Vec3(0.0, 0.0, -model_.total_mass() * model_.gravity);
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
  have_sample_ = false;
  next_sample_t_ = initial.t;
  last_sample_t_ = initial.t;
  last_force_ = Vec3(0.0, 0.0, -model_.total_mass() * model_.gravity);
}

ControlStatus ArduPilotSlungLaw::step(const ControllerInput& in, double dt, ControllerOutput& out) {
  if (!detail::valid_time_step(dt))
    return detail::hold(out, last_force_, ControlStatus::kInvalidTimeStep);
  if (!detail::valid_input(in) || !in.payload_p_N.allFinite() || !in.payload_v_N.allFinite())
    return detail::hold(out, last_force_, ControlStatus::kInvalidInput);
  const Vec3 p = in.eta.head<3>();
  const Vec3 v = in.nu.head<3>();

  // a payload position message at payload_rate
  const double period = 1.0 / params_.payload_rate;
  bool in_range = true;
  if (in.t + 1e-9 >= next_sample_t_) {
    const Vec3& v_L = in.payload_v_N;
    const Vec3 offset = in.payload_p_N - p;
    if (have_sample_) {
      const double h = in.t - last_sample_t_;
      a_L_ = (v_L - last_v_L_) / h;
      const double rc = params_.rest_offset_tc / (2.0 * M_PI);
      rest_ += (offset - rest_) * (h / (h + rc));
    } else {
      rest_ = offset;  // the script's first call resets the filter to the sample
    }
    rest_valid_ =
        have_sample_ && v_L.head<2>().norm() <= 1.0 && rest_.head<2>().norm() <= params_.dist_max;
    in_range = params_.dist_max <= 0.0 || offset.head<2>().norm() <= params_.dist_max;
    last_v_L_ = v_L;
    last_sample_t_ = in.t;
    have_sample_ = true;
    next_sample_t_ += period * std::max(1.0, std::floor((in.t - next_sample_t_) / period) + 1.0);
  }

  // the script's velocity offset, integrated into the position offset
  if (in_range) {
    const Vec3 rest = rest_valid_ ? Vec3(rest_.x(), rest_.y(), 0.0) : Vec3::Zero();
    v_off_ = -params_.vel_p * Vec3(a_L_.x(), a_L_.y(), 0.0) - params_.wp_pos_p * (p_off_ + rest);
    v_off_.z() = 0.0;
  }
  const Vec3 p_off_next = p_off_ + v_off_ * dt;

  // AC_PosControl's shaping of the flown offset toward the target: acceleration and jerk
  // limited
  const double a_max = params_.shaping_accel, j_max = params_.shaping_jerk;
  const Vec3 a_want = detail::clamp_norm((v_off_ - v_fly_) * (j_max / a_max), a_max);
  const Vec3 a_next = a_fly_ + detail::clamp_norm(a_want - a_fly_, j_max * dt);
  const Vec3 v_next = v_fly_ + a_next * dt;
  const Vec3 p_next = p_fly_ + v_next * dt;

  Vec3 f;
  if (!pid_.update(p, v, in.reference.r + p_fly_, in.reference.dr + v_fly_,
                   in.reference.ddr + a_fly_, dt, f))
    return detail::hold(out, last_force_, ControlStatus::kNumericalFailure);
  p_off_ = p_off_next;
  a_fly_ = a_next;
  v_fly_ = v_next;
  p_fly_ = p_next;
  return detail::accept(in, f, pid_.wind_estimate(), last_force_, out);
}

}  // namespace slung
