#include "slung/model/attitude.hpp"

#include <algorithm>
#include <cmath>

#include "slung/core/rk4.hpp"

namespace slung {

Vec3 euler_zyx(const Eigen::Quaterniond& q) {
  const Mat3 R = q.toRotationMatrix();
  const double pitch = std::asin(std::clamp(-R(2, 0), -1.0, 1.0));
  return {std::atan2(R(2, 1), R(2, 2)), pitch, std::atan2(R(1, 0), R(0, 0))};
}

Eigen::Quaterniond quaternion_zyx(double roll, double pitch, double yaw) {
  return Eigen::AngleAxisd(yaw, Vec3::UnitZ()) * Eigen::AngleAxisd(pitch, Vec3::UnitY()) *
         Eigen::AngleAxisd(roll, Vec3::UnitX());
}

Vec3 rotation_vector(const Eigen::Quaterniond& q_in) {
  Eigen::Quaterniond q = q_in.normalized();
  if (q.w() < 0.0) q.coeffs() = -q.coeffs();
  const double s = q.vec().norm();
  if (s < 1e-12) return 2.0 * q.vec();
  return 2.0 * std::atan2(s, q.w()) / s * q.vec();
}

Eigen::Quaterniond quaternion_of(const Vec3& r) {
  const double a = r.norm();
  const double half = 0.5 * a;
  // sin(a/2)/a without the 0/0 at a = 0
  const double k = a < 1e-8 ? 0.5 - a * a / 48.0 : std::sin(half) / a;
  return Eigen::Quaterniond(std::cos(half), k * r.x(), k * r.y(), k * r.z());
}

Vec3 thrust_force(const AttitudeState& s) { return s.q_NB * Vec3(0.0, 0.0, -s.thrust); }

void attitude_command(const AttitudeState& s, const AttitudeSetpoint& sp,
                      const AttitudeLoopParams& p, double& thrust, Vec3& torque_B) {
  thrust = sp.thrust_force * p.thrust_scale;
  // angle error as a body-frame rotation vector (shortest way)
  Eigen::Quaterniond qe = s.q_NB.conjugate() * quaternion_zyx(sp.roll, sp.pitch, sp.yaw);
  if (qe.w() < 0.0) qe.coeffs() = -qe.coeffs();
  const double vn = qe.vec().norm();
  const Vec3 error =
      vn > 1e-12 ? (2.0 * std::atan2(vn, qe.w()) / vn) * qe.vec() : Vec3(2.0 * qe.vec());
  // rate command, limited like an autopilot's
  Vec3 rate = error / p.time_constant;
  const double xy = std::hypot(rate.x(), rate.y());
  if (xy > p.max_rate) rate.head<2>() *= p.max_rate / xy;
  rate.z() = std::clamp(rate.z(), -p.max_yaw_rate, p.max_yaw_rate);
  // rate loop with gyroscopic feed-forward
  const Vec3 J = p.inertia;
  const Vec3 Jw = J.cwiseProduct(s.omega_B);
  torque_B = J.cwiseProduct(p.rate_bandwidth * (rate - s.omega_B)) + s.omega_B.cross(Jw);
}

namespace {

// the rigid body's part of the state, and its derivative
struct Body {
  Eigen::Quaterniond q;
  Vec3 omega;
};

struct Derivative {
  Eigen::Vector4d q_dot;  // (w, x, y, z)
  Vec3 omega_dot;
};

Derivative operator+(const Derivative& a, const Derivative& b) {
  return {a.q_dot + b.q_dot, a.omega_dot + b.omega_dot};
}

Derivative operator*(double c, const Derivative& k) { return {c * k.q_dot, c * k.omega_dot}; }

Derivative derivative(const Eigen::Quaterniond& q, const Vec3& w, const Vec3& torque_N,
                      const Vec3& J) {
  // J w' = tau_B - w x J w, tau_B = R^T tau_N; q' = 0.5 q (0, w)
  const Vec3 tau_B = q.conjugate() * torque_N;
  Derivative d;
  d.omega_dot = (tau_B - w.cross(J.cwiseProduct(w))).cwiseQuotient(J);
  const Eigen::Quaterniond qw = q * Eigen::Quaterniond(0.0, w.x(), w.y(), w.z());
  d.q_dot << 0.5 * qw.w(), 0.5 * qw.x(), 0.5 * qw.y(), 0.5 * qw.z();
  return d;
}

// x + h k, the quaternion by its (w, x, y, z) components
Body advanced(const Body& b, const Derivative& k, double h) {
  const Eigen::Quaterniond& q = b.q;
  const Eigen::Vector4d& dq = k.q_dot;
  return {Eigen::Quaterniond(q.w() + h * dq(0), q.x() + h * dq(1), q.y() + h * dq(2),
                             q.z() + h * dq(3)),
          b.omega + h * k.omega_dot};
}

}  // namespace

void motor_update(AttitudeState& s, double thrust_cmd, const Vec3& torque_cmd_B,
                  const AttitudeLoopParams& p, double dt) {
  if (p.motor_time_constant > 0.0) {
    const double a = std::exp(-dt / p.motor_time_constant);
    s.thrust = a * s.thrust + (1.0 - a) * thrust_cmd;
    s.torque_B = a * s.torque_B + (1.0 - a) * torque_cmd_B;
  } else {
    s.thrust = thrust_cmd;
    s.torque_B = torque_cmd_B;
  }
}

void attitude_rk4_step(AttitudeState& s, const Vec3& torque_N, const AttitudeLoopParams& p,
                       double dt) {
  const auto f = [&](const Body& b) { return derivative(b.q, b.omega, torque_N, p.inertia); };
  const Body b = rk4_step(Body{s.q_NB, s.omega_B}, dt, f, advanced);
  s.q_NB = b.q.normalized();
  s.omega_B = b.omega;
}

}  // namespace slung
