#include "slung/flight/payload_fix.hpp"

#include <algorithm>
#include <cmath>
#include <numbers>

namespace slung::flight {

bool payload_offset(const GeoFix& vehicle, const GeoFix& payload, double max_extrapolation,
                    Vec3& r_N) {
  constexpr double kEarthRadius = 6378137.0;  // [m] WGS-84 semi-major axis
  constexpr double kDeg = std::numbers::pi / 180.0;
  const double dt = payload.t_s - vehicle.t_s;
  if (!(std::abs(dt) <= max_extrapolation)) return false;
  const Vec3 carried = vehicle.v_N * dt;
  const double north = (payload.lat_deg - vehicle.lat_deg) * kDeg * kEarthRadius;
  const double east = (payload.lon_deg - vehicle.lon_deg) * kDeg * kEarthRadius *
                      std::cos(0.5 * (payload.lat_deg + vehicle.lat_deg) * kDeg);
  const double down = -(payload.alt_m - vehicle.alt_m);
  const Vec3 r = Vec3(north, east, down) - carried;
  if (!r.allFinite()) return false;
  r_N = r;
  return true;
}

bool load_angles_from_offset(const Vec3& r_N, double min_length, double max_length,
                             LoadAngles& out) {
  const double length = r_N.norm();
  if (!std::isfinite(length) || !(length >= min_length) || !(length <= max_length) ||
      !(r_N.z() > 0.0))
    return false;
  const Vec3 n = r_N / length;
  LoadAngles a;
  a.theta = std::asin(std::clamp(n.x(), -1.0, 1.0));
  a.phi = std::atan2(-n.y(), n.z());
  out = a;
  return true;
}

}  // namespace slung::flight
