#include "slung/control/ardupilot_slung.hpp"

#include <cmath>

#include "baseline_common.hpp"
#include "slung/control/flight_controller.hpp"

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
  s_ = State{};
  s_.last_sent_t = s_.next_sample_t = s_.last_sample_t = initial.t;
  last_force_ = detail::hover_force(model_);
}

ControlStatus ArduPilotSlungLaw::step(const ControllerInput& in, double dt, ControllerOutput& out) {
  if (!detail::valid_time_step(dt))
    return detail::hold(out, last_force_, ControlStatus::kInvalidTimeStep);
  if (!detail::valid_input(in) || !in.payload_p_N.allFinite() || !in.payload_v_N.allFinite())
    return detail::hold(out, last_force_, ControlStatus::kInvalidInput);
  const Vec3 p = in.eta.head<3>();
  const Vec3 v = in.nu.head<3>();
  State n = s_;  // kept only if the step succeeds

  // a payload position message at payload_rate
  const double period = 1.0 / params_.payload_rate;
  if (in.t + 1e-9 >= n.next_sample_t) {
    const Vec3& v_L = in.payload_v_N;
    const Vec3 offset = in.payload_p_N - p;
    if (n.have_sample) {
      const double h = in.t - n.last_sample_t;
      n.a_L = (v_L - n.last_v_L) / h;
      const double rc = params_.rest_offset_tc / (2.0 * M_PI);
      n.rest += (offset - n.rest) * (h / (h + rc));
    } else {
      n.rest = offset;  // the script's first call resets the filter to the sample
    }
    n.rest_valid =
        n.have_sample && v_L.head<2>().norm() <= 1.0 && n.rest.head<2>().norm() <= params_.dist_max;
    // beyond dist_max the script sends nothing until the next sample shows it back in range
    n.in_range = params_.dist_max <= 0.0 || offset.head<2>().norm() <= params_.dist_max;
    n.last_v_L = v_L;
    n.last_sample_t = in.t;
    n.have_sample = true;
    n.next_sample_t += period * std::max(1.0, std::floor((in.t - n.next_sample_t) / period) + 1.0);
  }

  // the script's velocity offset, integrated into the position offset; AC_PosControl drops
  // offset targets not refreshed for 3 s
  if (n.in_range) {
    const Vec3 r_off = n.rest_valid ? Vec3(n.rest.x(), n.rest.y(), 0.0) : Vec3::Zero();
    n.v_off =
        -params_.vel_p * Vec3(n.a_L.x(), n.a_L.y(), 0.0) - params_.wp_pos_p * (n.p_off + r_off);
    n.v_off.z() = 0.0;
    n.last_sent_t = in.t;
  } else if (in.t - n.last_sent_t > kOffsetTimeout) {
    n.v_off.setZero();
    n.p_off.setZero();
  }

  // AC_PosControl's shaping of the flown offset toward the target's position and velocity:
  // a critically damped kinematic follower (velocity gain k = j / a, position gain k^2 / 4),
  // acceleration and jerk limited
  const double a_max = params_.shaping_accel, j_max = params_.shaping_jerk;
  const double k = j_max / a_max;
  const Vec3 a_want =
      saturate_norm(k * (n.v_off - s_.v_fly) + 0.25 * k * k * (n.p_off - s_.p_fly), a_max);
  n.a_fly = s_.a_fly + saturate_norm(a_want - s_.a_fly, j_max * dt);
  n.v_fly = s_.v_fly + n.a_fly * dt;
  n.p_fly = s_.p_fly + n.v_fly * dt;
  n.p_off += n.v_off * dt;

  // the cascade flies the reference plus the offset flown so far
  Vec3 f;
  if (!n.a_L.allFinite() || !n.rest.allFinite() || !n.p_fly.allFinite() ||
      !pid_.update(p, v, in.reference.r + s_.p_fly, in.reference.dr + s_.v_fly,
                   in.reference.ddr + s_.a_fly, dt, f))
    return detail::hold(out, last_force_, ControlStatus::kNumericalFailure);
  s_ = n;
  return detail::accept(in, f, pid_.wind_estimate(), last_force_, out);
}

namespace {
void ardupilot_slung_fields(ParamFieldSink& f) {
  number_field<ArduPilotSlungParams>(
      f, "ardupilot_slung", "ardupilot_slung.vel_p", "s", ParamRange{0.0, 10.0, false, false},
      "Payload acceleration to velocity offset (SLUP_VEL_P)", &ArduPilotSlungParams::vel_p);
  number_field<ArduPilotSlungParams>(
      f, "ardupilot_slung", "ardupilot_slung.wp_pos_p", "1/s", ParamRange{0.0, 10.0, false, false},
      "Return of the offset to the waypoint (SLUP_WP_POS_P)", &ArduPilotSlungParams::wp_pos_p);
  number_field<ArduPilotSlungParams>(
      f, "ardupilot_slung", "ardupilot_slung.rest_offset_tc", "s",
      ParamRange{0.0, 1000.0, true, false},
      "Resting-offset filter constant; the filter's time constant is TC / (2 pi) (SLUP_RESTOFS_TC)",
      &ArduPilotSlungParams::rest_offset_tc);
  number_field<ArduPilotSlungParams>(f, "ardupilot_slung", "ardupilot_slung.dist_max", "m",
                                     ParamRange{0.0, 1000.0, false, false},
                                     "Control only while the payload is within this horizontally; "
                                     "0 = no limit, resting offset never valid (SLUP_DIST_MAX)",
                                     &ArduPilotSlungParams::dist_max);
  number_field<ArduPilotSlungParams>(f, "ardupilot_slung", "ardupilot_slung.payload_rate", "Hz",
                                     ParamRange{0.0, 1000.0, true, false},
                                     "Rate of the payload position messages the law differences",
                                     &ArduPilotSlungParams::payload_rate);
  number_field<ArduPilotSlungParams>(
      f, "ardupilot_slung", "ardupilot_slung.shaping_accel", "m/s^2", positive_range(),
      "AC_PosControl's acceleration limit when it shapes the offsets (WPNAV_ACCEL)",
      &ArduPilotSlungParams::shaping_accel);
  number_field<ArduPilotSlungParams>(
      f, "ardupilot_slung", "ardupilot_slung.shaping_jerk", "m/s^3", positive_range(),
      "AC_PosControl's jerk limit when it shapes the offsets (PSC_JERK_XY)",
      &ArduPilotSlungParams::shaping_jerk);
}
}  // namespace

ControllerPart ardupilot_slung_part() {
  return feedback_part("ardupilot_slung", "pid with ArduPilot's slung-payload law",
                       &ardupilot_slung_fields,
                       [](const FlightControllerConfig& c) -> std::unique_ptr<Controller> {
                         return std::make_unique<ArduPilotSlungLaw>(
                             c.model, c.params.value<CascadeGains>("pid"),
                             c.params.value<ArduPilotSlungParams>("ardupilot_slung"));
                       });
}

}  // namespace slung
