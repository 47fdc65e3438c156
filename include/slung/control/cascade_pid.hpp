#pragma once
// Load-unaware cascaded position control, as a multirotor autopilot flies by default
// (ArduPilot AC_PosControl, PX4 mc_pos_control): position P -> velocity PID -> acceleration,
// with the reference's velocity and acceleration fed forward and the speed, acceleration
// and integrator limited:
//
//   v* = sat_v(dr + Kp (r - p))
//   a* = sat_a(ddr + Kv (v* - v) + I + Kd d/dt(v* - v)),  I' = Ki (v* - v), |I| <= I_max
//   F  = m (a* - g e3)                       (m = m_c + m_L: the hover thrust learned with
//                                             the load on, as MOT_THST_HOVER learns it)
//
// The derivative acts on the velocity error through a first-order low-pass filter (as
// ArduPilot's PSC_VELXY_FLTD); while the acceleration is at its limit the integral holds
// (AC_PID's limit flag). The load angles are not used. The horizontal defaults and the
// vertical P gains are ArduPilot's Copter 4.x PSC_* values in SI units; the vertical
// velocity loop is a PI in acceleration units of our own (vel_i_z, i_max_z: ArduPilot
// closes an acceleration PID on throttle instead) (docs/benchmarks.md).

#include "slung/control/controller.hpp"

namespace slung {

struct CascadeGains {
  double pos_p_xy = 1.0;       ///< Kp horizontal [1/s] (PSC_POSXY_P)
  double pos_p_z = 1.0;        ///< Kp vertical [1/s] (PSC_POSZ_P)
  double vel_p_xy = 2.0;       ///< Kv horizontal [1/s] (PSC_VELXY_P)
  double vel_i_xy = 1.0;       ///< Ki horizontal [1/s^2] (PSC_VELXY_I)
  double vel_d_xy = 0.5;       ///< Kd horizontal [-] (PSC_VELXY_D)
  double vel_p_z = 5.0;        ///< Kv vertical [1/s] (PSC_VELZ_P)
  double vel_i_z = 2.0;        ///< Ki vertical [1/s^2]
  double vel_d_z = 0.0;        ///< Kd vertical [-]
  double d_filter_hz = 5.0;    ///< cut-off of the derivative's low-pass [Hz] (PSC_VELXY_FLTD)
  double i_max_xy = 10.0;      ///< |I| horizontal [m/s^2] (PSC_VELXY_IMAX 1000 cm/s^2)
  double i_max_z = 5.0;        ///< |I| vertical [m/s^2]
  double speed_max_xy = 10.0;  ///< horizontal speed limit [m/s] (WPNAV_SPEED)
  double speed_up = 2.5;       ///< climb-rate limit [m/s] (WPNAV_SPEED_UP)
  double speed_down = 1.5;     ///< descent-rate limit [m/s] (WPNAV_SPEED_DN)
  double accel_max_xy = 5.0;   ///< horizontal acceleration limit [m/s^2]
  double accel_max_z = 2.5;    ///< vertical acceleration limit [m/s^2]
};

/// The cascade's arithmetic, usable inside other laws (the ArduPilot slung-payload law adds
/// its offsets to the reference it is given).
class CascadePid {
 public:
  CascadePid(const SlungParams& model, const CascadeGains& gains);
  void reset();
  /// One step toward reference (r, dr, ddr) from position p and velocity v [m, m/s]. Returns
  /// the force F [N]; false (nothing changed) on non-finite input.
  bool update(const Vec3& p, const Vec3& v, const Vec3& r, const Vec3& dr, const Vec3& ddr,
              double dt, Vec3& force_N);
  /// The force the integrator supplies against a disturbance, negated: w_hat = -m I [N].
  Vec3 wind_estimate() const;
  const CascadeGains& gains() const { return gains_; }
  const SlungParams& model() const { return model_; }
  /// The integrator, the derivative's filter and the last error (core/loop_state.hpp).
  void visit_state(StateVisitor& v) {
    v("integral", integral_);
    v("derivative", d_state_);
    v("last_error", last_error_);
  }

 private:
  SlungParams model_;
  CascadeGains gains_;
  Vec3 integral_ = Vec3::Zero();  ///< I [m/s^2]
  Vec3 d_state_ = Vec3::Zero();   ///< filtered derivative of the velocity error [m/s^2]
  Vec3 last_error_ = Vec3::Zero();
  bool have_last_ = false;
};

/// The cascade behind the Controller interface.
class CascadePidLaw final : public CopyableController<CascadePidLaw> {
 public:
  CascadePidLaw(const SlungParams& model, const CascadeGains& gains);
  void start(const ControllerInput& initial) override;
  ControlStatus step(const ControllerInput& input, double dt, ControllerOutput& output) override;
  const char* name() const override { return "pid"; }
  void visit_state(StateVisitor& v) override { pid_.visit_state(v); }

 private:
  CascadePid pid_;
  Vec3 last_force_;
};

/// The registration of controller.type pid and its fields controller.pid.*.
ControllerPart pid_part();

}  // namespace slung
