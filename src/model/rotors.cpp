#include "slung/model/rotors.hpp"

#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>
#include <numbers>

namespace slung {

namespace {

// ArduPilot's quad X (AP_MotorsMatrix, MOTOR_FRAME_TYPE_X): angle from the nose, clockwise
// [deg], and the sense of the propeller's drag torque on the body (+1: CCW propeller)
constexpr std::array<double, kRotors> kAngleDeg = {45.0, -135.0, -45.0, 135.0};
constexpr std::array<double, kRotors> kYawSense = {1.0, 1.0, -1.0, -1.0};

}  // namespace

double rotor_thrust(double pwm_us, const RotorParams& p) {
  if (!std::isfinite(pwm_us) || !(p.pwm_max > p.pwm_min)) return 0.0;
  const double u = std::clamp((pwm_us - p.pwm_min) / (p.pwm_max - p.pwm_min), 0.0, 1.0);
  return p.max_thrust * ((1.0 - p.expo) * u + p.expo * u * u);
}

double rotor_pwm(double thrust, const RotorParams& p) {
  const double f = std::clamp(thrust / p.max_thrust, 0.0, 1.0);
  double u = f;         // the linear curve
  if (p.expo > 1e-9) {  // expo u^2 + (1 - expo) u - f = 0, the positive root
    const double b = 1.0 - p.expo;
    u = (-b + std::sqrt(b * b + 4.0 * p.expo * f)) / (2.0 * p.expo);
  }
  return p.pwm_min + u * (p.pwm_max - p.pwm_min);
}

void rotor_wrench(const RotorArray& thrusts, const RotorParams& p, double& thrust, Vec3& torque_B) {
  constexpr double kDeg = std::numbers::pi / 180.0;
  thrust = 0.0;
  torque_B.setZero();
  for (int i = 0; i < kRotors; ++i) {
    const double t = std::isfinite(thrusts[static_cast<std::size_t>(i)])
                         ? std::max(thrusts[static_cast<std::size_t>(i)], 0.0)
                         : 0.0;
    const double a = kAngleDeg[static_cast<std::size_t>(i)] * kDeg;
    const Vec3 r(p.arm_length * std::cos(a), p.arm_length * std::sin(a), 0.0);
    thrust += t;
    torque_B += r.cross(Vec3(0.0, 0.0, -t));
    torque_B.z() += kYawSense[static_cast<std::size_t>(i)] * p.yaw_moment * t;
  }
}

void rotor_update(RotorArray& thrusts, const RotorArray& pwm_us, const RotorParams& p, double dt) {
  const double a = p.time_constant > 0.0 ? 1.0 - std::exp(-dt / p.time_constant) : 1.0;
  for (std::size_t i = 0; i < thrusts.size(); ++i) {
    const double target = rotor_thrust(pwm_us[i], p);
    thrusts[i] += a * (target - thrusts[i]);
  }
}

}  // namespace slung
