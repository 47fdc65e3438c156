#pragma once
// The vehicle's attitude in flight (paper Sec. 5.1: the autopilot tracks attitude and thrust
// set-points): a rigid body with inertia J, an autopilot-like cascaded attitude controller
// (angle error -> rate command with limits -> rate loop -> torque), optional first-order
// motor lag, and thrust along -z of the body. The load hangs at the centre of mass, so the
// attitude does not feel it (paper Sec. 3); the translational plant receives
// F = R_NB (0, 0, -T).

#include <Eigen/Geometry>

#include "slung/core/attitude_setpoint.hpp"
#include "slung/core/types.hpp"

namespace slung {

/// Defaults: a ~2.5 kg hexacopter of ~0.55 m span (motor mass at the arms): Ixx = Iyy =
/// 0.03, Izz = 0.05 kg m^2; attitude time constant 0.15 s; 200 deg/s roll/pitch rate limit.
struct AttitudeLoopParams {
  Vec3 inertia = Vec3(0.03, 0.03, 0.05);  ///< principal moments Ixx, Iyy, Izz [kg m^2]
  double time_constant = 0.15;            ///< angle loop: rate command = angle error / tau [s]
  double max_rate = 3.5;                  ///< roll/pitch rate limit [rad/s]
  double max_yaw_rate = 1.5;              ///< yaw rate limit [rad/s]
  double rate_bandwidth = 25.0;      ///< rate loop: torque = J bw (w_cmd - w) + w x J w [rad/s]
  double motor_time_constant = 0.0;  ///< first-order lag of thrust and torque [s] (0 = none)
  /// thrust produced per newton commanded [-]: an error of the thrust map k_f (1 = exact)
  double thrust_scale = 1.0;
};

struct AttitudeState {
  Eigen::Quaterniond q_NB = Eigen::Quaterniond::Identity();  ///< body to NED
  Vec3 omega_B = Vec3::Zero();                               ///< body rates [rad/s]
  double thrust = 0.0;                                       ///< thrust the motors produce now [N]
  Vec3 torque_B = Vec3::Zero();  ///< torque the motors produce now [N m]
};

/// zyx Euler angles (roll, pitch, yaw) [rad] of a rotation.
Vec3 euler_zyx(const Eigen::Quaterniond& q_NB);
Eigen::Quaterniond quaternion_zyx(double roll, double pitch, double yaw);
/// The rotation vector (axis times angle [rad], angle in [0, pi]) of a rotation, and back.
Vec3 rotation_vector(const Eigen::Quaterniond& q);
Eigen::Quaterniond quaternion_of(const Vec3& rotation_vector);

/// The inertial force of the thrust [N]: R_NB (0, 0, -T).
Vec3 thrust_force(const AttitudeState& state);

/// What the autopilot commands for a set-point: thrust [N] (k_f f, within the limits of the
/// set-point) and body torque [N m].
void attitude_command(const AttitudeState& state, const AttitudeSetpoint& setpoint,
                      const AttitudeLoopParams& params, double& thrust, Vec3& torque_B);

/// The motors over one step towards the command: first-order lag (exact), or none.
void motor_update(AttitudeState& state, double thrust_cmd, const Vec3& torque_cmd_B,
                  const AttitudeLoopParams& params, double dt);

/// One RK4 step of the rigid body with a torque held constant in NED [N m] over the step
/// (q renormalized). Euler's equations: J w' = tau_B - w x J w, q' = q (0, w) / 2.
void attitude_rk4_step(AttitudeState& state, const Vec3& torque_N, const AttitudeLoopParams& params,
                       double dt);

}  // namespace slung
