#include "slung/control/force_to_attitude.hpp"

#include <algorithm>
#include <cmath>
#include <numbers>

namespace slung {

namespace {

Vec3 rotate_z(const Vec3& v, double angle) {
  const double c = std::cos(angle), s = std::sin(angle);
  return {c * v.x() - s * v.y(), s * v.x() + c * v.y(), v.z()};
}

}  // namespace

AttitudeSetpoint force_to_attitude(const Vec3& force_N, double yaw, const AttitudeLimits& limits,
                                   AttitudeMapping mapping) {
  AttitudeSetpoint sp;
  sp.yaw = std::isfinite(yaw) ? yaw : 0.0;
  const double k_f = thrust_coefficient(limits);
  const double f_min = limits.thrust_min * k_f;
  if (!force_N.allFinite()) {
    sp.thrust = limits.hover_thrust;
    sp.thrust_force = limits.hover_force;
    sp.tilt_limited = sp.thrust_limited = true;
    return sp;
  }

  // F^b: rotate by -psi about z
  Vec3 Fb = rotate_z(force_N, -sp.yaw);

  // tilt limit: keep the azimuth and the vertical (up) component, shorten the horizontal one
  double up = -Fb.z();
  const double horizontal = std::hypot(Fb.x(), Fb.y());
  const double tan_max = std::tan(limits.max_tilt);
  if (up <= 0.0 || horizontal > up * tan_max) {
    sp.tilt_limited = true;
    if (up <= 0.0) up = f_min * std::cos(limits.max_tilt);  // cannot push down: least thrust
    const double h = up * tan_max;
    if (horizontal > 0.0) {
      Fb.x() *= h / horizontal;
      Fb.y() *= h / horizontal;
    }
    Fb.z() = -up;
  }

  if (mapping == AttitudeMapping::kExact) {
    double norm = Fb.norm();
    // thrust limit on |F^b| along the same direction
    const double clamped = std::clamp(norm, f_min, limits.thrust_max * k_f);
    if (clamped != norm) sp.thrust_limited = true;
    sp.roll = std::asin(std::clamp(Fb.y() / norm, -1.0, 1.0));
    sp.pitch = std::atan2(-Fb.x(), -Fb.z());
    sp.thrust_force = clamped;
  } else {
    // (72)-(73), with m g the hover weight
    const double mg = limits.hover_force;
    sp.pitch = std::atan(-Fb.x() / mg);
    sp.roll = std::atan(Fb.y() * std::cos(sp.pitch) / mg);
    // the approximation can tilt past the limit when -F_z^b < m g: scale both angles back
    auto tilt_of = [&](double k) {
      return std::acos(std::clamp(std::cos(k * sp.roll) * std::cos(k * sp.pitch), -1.0, 1.0));
    };
    if (tilt_of(1.0) > limits.max_tilt) {
      sp.tilt_limited = true;
      double lo = 0.0, hi = 1.0;  // tilt grows monotonically with the scale k
      for (int i = 0; i < 60; ++i)
        (tilt_of(0.5 * (lo + hi)) > limits.max_tilt ? hi : lo) = 0.5 * (lo + hi);
      sp.roll *= lo;
      sp.pitch *= lo;
    }
    // (71) for f: keep the requested vertical force
    const double thrust = -Fb.z() / (std::cos(sp.roll) * std::cos(sp.pitch));
    const double clamped = std::clamp(thrust, f_min, limits.thrust_max * k_f);
    if (clamped != thrust) sp.thrust_limited = true;
    sp.thrust_force = clamped;
  }
  sp.thrust = sp.thrust_force / k_f;
  return sp;
}

Vec3 attitude_to_force(const AttitudeSetpoint& sp) {
  const double cph = std::cos(sp.roll), sph = std::sin(sp.roll);
  const double cth = std::cos(sp.pitch), sth = std::sin(sp.pitch);
  const Vec3 Fb(-sp.thrust_force * cph * sth, sp.thrust_force * sph, -sp.thrust_force * cph * cth);
  return rotate_z(Fb, sp.yaw);
}

double approximation_error_bound(double force_z_body, double hover_force) {
  const double lambda = -force_z_body / hover_force;
  if (!(lambda > 0.0)) return std::numbers::pi;
  return std::abs(std::numbers::pi / 2.0 - 2.0 * std::atan(std::sqrt(lambda)));
}

}  // namespace slung
