#pragma once
// Desired force to attitude and thrust set-points, paper Appendix A, eqs. (69)-(73).
//
// F^b = Rz(psi)^T F_N is the force in the yaw-rotated frame. With thrust k_f f along -z of
// a body with zyx Euler roll phi and pitch theta,
//   F_x^b = -k_f f cos(phi) sin(theta), F_y^b = k_f f sin(phi), F_z^b = -k_f f cos(phi) cos(theta)
// (69)-(71), whose exact solution is (docs/model.md, choice 6)
//   k_f f = |F^b|,  phi = asin(F_y^b / |F^b|),  theta = atan2(-F_x^b, -F_z^b).
// The approximation (72)-(73) assumes small vertical acceleration:
//   theta = atan(-F_x^b / (m g)),  phi = atan(F_y^b cos(theta) / (m g)).
// It is exact when F_z^b = -m g. With lambda = -F_z^b / (m g) > 0 both angle errors are
// bounded by |pi/2 - 2 atan(sqrt(lambda))| (about |lambda - 1| / 2 rad): see
// approximation_error_bound().

#include "slung/core/attitude_setpoint.hpp"
#include "slung/core/math.hpp"
#include "slung/core/types.hpp"

namespace slung {

enum class AttitudeMapping : unsigned char {
  kExact,        ///< (69)-(71) solved exactly
  kApproximate,  ///< (72)-(73); thrust from (71) so that the vertical force is kept
};

/// Limits and thrust scaling of the autopilot interface.
struct AttitudeLimits {
  double max_tilt = 35.0 * kDegToRad;  ///< [rad], tilt of -body z from up
  double thrust_min = 0.05;            ///< normalized thrust f lower limit [-]
  double thrust_max = 0.95;            ///< normalized thrust f upper limit [-]
  double hover_thrust = 0.5;           ///< f that holds hover_force [-] (paper: 0.5)
  double hover_force = 27.0 * 0.981;   ///< [N] weight carried at hover, (m_c + m_L) g
};

/// k_f of (69)-(71) [N per unit f].
inline double thrust_coefficient(const AttitudeLimits& limits) {
  return limits.hover_force / limits.hover_thrust;
}

/// The set-point that realizes F_N (NED, [N]) at yaw psi [rad] (the current and desired
/// yaw: psi_d is free, Appendix A), within the limits. Never returns a non-finite value:
/// a non-finite F gives the hover set-point with both limit flags set.
AttitudeSetpoint force_to_attitude(const Vec3& force_N, double yaw, const AttitudeLimits& limits,
                                   AttitudeMapping mapping = AttitudeMapping::kExact);

/// The force (69)-(71) that a set-point produces, rotated back to NED [N].
Vec3 attitude_to_force(const AttitudeSetpoint& setpoint);

/// Bound on |angle_approx - angle_exact| [rad] for either angle, given F_z^b < 0.
double approximation_error_bound(double force_z_body, double hover_force);

}  // namespace slung
