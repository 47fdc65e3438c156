#include "slung/control/cascade_pid.hpp"

#include <algorithm>
#include <cmath>

#include "baseline_common.hpp"
#include "slung/control/flight_controller.hpp"

namespace slung {

CascadePid::CascadePid(const SlungParams& model, const CascadeGains& gains)
    : model_(model), gains_(gains) {
  reset();
}

void CascadePid::reset() {
  integral_.setZero();
  d_state_.setZero();
  last_error_.setZero();
  have_last_ = false;
}

bool CascadePid::update(const Vec3& p, const Vec3& v, const Vec3& r, const Vec3& dr,
                        const Vec3& ddr, double dt, Vec3& force_N) {
  if (!p.allFinite() || !v.allFinite() || !r.allFinite() || !dr.allFinite() || !ddr.allFinite() ||
      !detail::valid_time_step(dt))
    return false;
  const CascadeGains& g = gains_;
  // position P with the reference velocity fed forward, speed-limited
  Vec3 v_target = dr;
  v_target.head<2>() += g.pos_p_xy * (r - p).head<2>();
  v_target.z() += g.pos_p_z * (r.z() - p.z());
  detail::limit_horizontal(v_target, g.speed_max_xy);
  v_target.z() = std::clamp(v_target.z(), -g.speed_up, g.speed_down);  // NED: up is -z

  // velocity PID with the reference acceleration fed forward
  const Vec3 e = v_target - v;
  const Vec3 kp(g.vel_p_xy, g.vel_p_xy, g.vel_p_z);
  const Vec3 ki(g.vel_i_xy, g.vel_i_xy, g.vel_i_z);
  const Vec3 kd(g.vel_d_xy, g.vel_d_xy, g.vel_d_z);
  // derivative of the error, low-passed (first order, exact discretization)
  const Vec3 raw = have_last_ ? Vec3((e - last_error_) / dt) : Vec3::Zero();
  const double a = 1.0 - std::exp(-2.0 * M_PI * g.d_filter_hz * dt);
  const Vec3 d_next = d_state_ + a * (raw - d_state_);
  Vec3 i_next = integral_ + ki.cwiseProduct(e) * dt;
  detail::limit_horizontal(i_next, g.i_max_xy);
  i_next.z() = std::clamp(i_next.z(), -g.i_max_z, g.i_max_z);

  Vec3 accel = ddr + kp.cwiseProduct(e) + i_next + kd.cwiseProduct(d_next);
  // at a limit the integral holds (AC_PID's limit flag: no wind-up against saturation)
  if (detail::limit_horizontal(accel, g.accel_max_xy)) i_next.head<2>() = integral_.head<2>();
  if (std::abs(accel.z()) > g.accel_max_z) {
    accel.z() = std::clamp(accel.z(), -g.accel_max_z, g.accel_max_z);
    i_next.z() = integral_.z();
  }

  const Vec3 f = model_.total_mass() * (accel - model_.gravity * Vec3::UnitZ());
  if (!f.allFinite()) return false;
  integral_ = i_next;
  d_state_ = d_next;
  last_error_ = e;
  have_last_ = true;
  force_N = f;
  return true;
}

Vec3 CascadePid::wind_estimate() const { return -model_.total_mass() * integral_; }

CascadePidLaw::CascadePidLaw(const SlungParams& model, const CascadeGains& gains)
    : pid_(model, gains), last_force_(detail::hover_force(model)) {}

void CascadePidLaw::start(const ControllerInput&) {
  pid_.reset();
  last_force_ = detail::hover_force(pid_.model());
}

ControlStatus CascadePidLaw::step(const ControllerInput& in, double dt, ControllerOutput& out) {
  if (!detail::valid_time_step(dt))
    return detail::hold(out, last_force_, ControlStatus::kInvalidTimeStep);
  if (!detail::valid_input(in)) return detail::hold(out, last_force_, ControlStatus::kInvalidInput);
  Vec3 f;
  if (!pid_.update(in.eta.head<3>(), in.nu.head<3>(), in.reference.r, in.reference.dr,
                   in.reference.ddr, dt, f))
    return detail::hold(out, last_force_, ControlStatus::kNumericalFailure);
  return detail::accept(in, f, pid_.wind_estimate(), last_force_, out);
}

namespace {
void pid_fields(ParamFieldSink& f) {
  number_field<CascadeGains>(f, "pid", "pid.pos_p_xy", "1/s", positive_range(),
                             "Position P, horizontal (PSC_POSXY_P)", &CascadeGains::pos_p_xy);
  number_field<CascadeGains>(f, "pid", "pid.pos_p_z", "1/s", positive_range(),
                             "Position P, vertical (PSC_POSZ_P)", &CascadeGains::pos_p_z);
  number_field<CascadeGains>(f, "pid", "pid.vel_p_xy", "1/s", positive_range(),
                             "Velocity P, horizontal (PSC_VELXY_P)", &CascadeGains::vel_p_xy);
  number_field<CascadeGains>(f, "pid", "pid.vel_i_xy", "1/s^2", non_negative_range(),
                             "Velocity I, horizontal (PSC_VELXY_I)", &CascadeGains::vel_i_xy);
  number_field<CascadeGains>(f, "pid", "pid.vel_d_xy", "-", non_negative_range(),
                             "Velocity D, horizontal (PSC_VELXY_D)", &CascadeGains::vel_d_xy);
  number_field<CascadeGains>(f, "pid", "pid.vel_p_z", "1/s", positive_range(),
                             "Velocity P, vertical (PSC_VELZ_P)", &CascadeGains::vel_p_z);
  number_field<CascadeGains>(f, "pid", "pid.vel_i_z", "1/s^2", non_negative_range(),
                             "Velocity I, vertical", &CascadeGains::vel_i_z);
  number_field<CascadeGains>(f, "pid", "pid.vel_d_z", "-", non_negative_range(),
                             "Velocity D, vertical", &CascadeGains::vel_d_z);
  number_field<CascadeGains>(f, "pid", "pid.d_filter_hz", "Hz", positive_range(),
                             "Low-pass cut-off of the velocity-error derivative (PSC_VELXY_FLTD)",
                             &CascadeGains::d_filter_hz);
  number_field<CascadeGains>(f, "pid", "pid.i_max_xy", "m/s^2", non_negative_range(),
                             "Horizontal integrator limit (PSC_VELXY_IMAX)",
                             &CascadeGains::i_max_xy);
  number_field<CascadeGains>(f, "pid", "pid.i_max_z", "m/s^2", non_negative_range(),
                             "Vertical integrator limit", &CascadeGains::i_max_z);
  number_field<CascadeGains>(f, "pid", "pid.speed_max_xy", "m/s",
                             ParamRange{0.0, 100.0, true, false},
                             "Horizontal speed limit (WPNAV_SPEED)", &CascadeGains::speed_max_xy);
  number_field<CascadeGains>(f, "pid", "pid.speed_up", "m/s", ParamRange{0.0, 100.0, true, false},
                             "Climb-rate limit (WPNAV_SPEED_UP)", &CascadeGains::speed_up);
  number_field<CascadeGains>(f, "pid", "pid.speed_down", "m/s", ParamRange{0.0, 100.0, true, false},
                             "Descent-rate limit (WPNAV_SPEED_DN)", &CascadeGains::speed_down);
  number_field<CascadeGains>(f, "pid", "pid.accel_max_xy", "m/s^2",
                             ParamRange{0.0, 100.0, true, false}, "Horizontal acceleration limit",
                             &CascadeGains::accel_max_xy);
  number_field<CascadeGains>(f, "pid", "pid.accel_max_z", "m/s^2",
                             ParamRange{0.0, 100.0, true, false}, "Vertical acceleration limit",
                             &CascadeGains::accel_max_z);
}
}  // namespace

ControllerPart pid_part() {
  return feedback_part("pid", "load-unaware cascaded position control", &pid_fields,
                       [](const FlightControllerConfig& c) -> std::unique_ptr<Controller> {
                         return std::make_unique<CascadePidLaw>(
                             c.model, c.params.value<CascadeGains>("pid"));
                       });
}

}  // namespace slung
