#pragma once
// The motors and propellers of a quad X in ArduPilot's motor order, from the PWM an
// autopilot outputs to the thrust and torque on the body: what slung serves as
// ArduPilot SITL's physics (`slung physics`, docs/flight.md), where ArduPilot's own attitude
// controller and mixer fly slung's vehicle in place of slung's attitude loop.
//
// Per motor i (ArduPilot's AP_MotorsMatrix quad X: motor 1 front right and 2 back left
// spinning CCW, 3 front left and 4 back right spinning CW):
//   u_i = clamp((pwm_i - pwm_min) / (pwm_max - pwm_min), 0, 1)
//   thrust T_i = max_thrust ((1 - expo) u_i + expo u_i^2)   (steady state; ArduPilot's
//       MOT_THST_EXPO linearizes this curve), reached with a first-order lag;
//   at r_i = arm_length (cos a_i, sin a_i, 0) in body FRD (a_i the motor's angle from the
//       nose, clockwise: 45, -135, -45, 135 deg), along -z: torque r_i x (0, 0, -T_i);
//   the propeller's drag torque about z: +yaw_moment T_i for a CCW propeller (the body
//       turns the other way: clockwise seen from above, a positive yaw in NED), - for CW.

#include <array>

#include "slung/core/types.hpp"

namespace slung {

inline constexpr int kRotors = 4;
using RotorArray = std::array<double, kRotors>;

struct RotorParams {
  double arm_length = 0.275;    ///< motor distance from the centre of mass [m] (0.55 m span)
  double max_thrust = 15.0;     ///< one motor's thrust at full PWM [N]
  double expo = 0.65;           ///< curvature of thrust against PWM (ArduPilot's default) [-]
  double yaw_moment = 0.016;    ///< propeller drag torque per newton of thrust [m]
  double time_constant = 0.03;  ///< first-order lag of each motor's thrust [s] (0 = none)
  double pwm_min = 1000.0;      ///< [us] no thrust
  double pwm_max = 2000.0;      ///< [us] max_thrust
};

/// The steady thrust [N] of one motor at this PWM [us]; a non-finite PWM gives none.
double rotor_thrust(double pwm_us, const RotorParams& p);

/// The PWM [us] that gives this steady thrust [N] (the inverse of rotor_thrust, within
/// [pwm_min, pwm_max]).
double rotor_pwm(double thrust, const RotorParams& p);

/// The total thrust [N] (along body -z) and the body torque [N m] of the motors' thrusts.
void rotor_wrench(const RotorArray& thrusts, const RotorParams& p, double& thrust, Vec3& torque_B);

/// The motors over dt towards their steady thrusts for the PWMs (the lag exact for a
/// held input).
void rotor_update(RotorArray& thrusts, const RotorArray& pwm_us, const RotorParams& p, double dt);

}  // namespace slung
