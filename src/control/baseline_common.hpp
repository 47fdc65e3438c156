#pragma once
// What every controller of src/control checks before it computes (private to the library).

#include <cmath>

#include "slung/control/backstepping.hpp"

namespace slung::detail {

inline bool valid_time_step(double dt) { return std::isfinite(dt) && dt > 0.0 && dt <= 1.0; }

inline bool valid_input(const ControllerInput& in) {
  return in.eta.allFinite() && in.nu.allFinite() && in.reference.r.allFinite() &&
         in.reference.dr.allFinite() && in.reference.ddr.allFinite() &&
         in.reference.dddr.allFinite();
}

/// Hold the last force and say why.
inline ControlStatus hold(ControllerOutput& out, const Vec3& last_force, ControlStatus status) {
  out.force_N = last_force;
  out.status = status;
  return status;
}

/// The errors every controller reports: z1 = p - r and [v - dr, load rates].
inline void report_errors(const ControllerInput& in, ControllerOutput& out) {
  out.position_error = in.eta.head<3>() - in.reference.r;
  out.velocity_error << in.nu.head<3>() - in.reference.dr, in.nu.tail<2>();
  out.alpha45.setZero();
}

/// Accept a computed force: it becomes the one held on bad input, and the output says ok.
inline ControlStatus accept(const ControllerInput& in, const Vec3& force, const Vec3& wind_estimate,
                            Vec3& last_force, ControllerOutput& out) {
  last_force = force;
  out.force_N = force;
  out.wind_estimate_N = wind_estimate;
  report_errors(in, out);
  out.status = ControlStatus::kOk;
  return out.status;
}

/// The force that holds the model's vehicle and load at rest: -(m_c + m_L) g e3 [N].
inline Vec3 hover_force(const SlungParams& model) {
  return Vec3(0.0, 0.0, -model.total_mass() * model.gravity);
}

/// Limit the horizontal part of v to a norm of limit; true if it was limited.
inline bool limit_horizontal(Vec3& v, double limit) {
  const double n = v.head<2>().norm();
  if (!(n > limit)) return false;
  v.head<2>() *= limit / n;
  return true;
}

}  // namespace slung::detail
