#pragma once
// Load angles from two GNSS fixes: the vehicle's and the payload's own (a payload with its
// own receiver and MAVLink system, as ArduPilot's simulated slung payload, SIM_SlungPayload,
// or the payload GPS that ArduPilot's copter-slung-payload.lua reads). The offset between the
// fixes is the cable; its direction gives the paper's angles (eqs. (12)-(13): n = r / |r|,
// theta_L = asin(n_x), phi_L = atan2(-n_y, n_z)). Pure functions: no socket, no clock.

#include "slung/core/types.hpp"
#include "slung/model/plant.hpp"

namespace slung::flight {

/// A GLOBAL_POSITION_INT as numbers: latitude, longitude [deg], altitude [m] (MSL), the
/// NED velocity [m/s] and the sender's time stamp [s].
struct GeoFix {
  double lat_deg = 0.0, lon_deg = 0.0, alt_m = 0.0;
  Vec3 v_N = Vec3::Zero();
  double t_s = 0.0;
};

/// The payload's offset from the vehicle [m], NED, on a local flat earth (WGS-84 equatorial
/// radius; over a cable's few metres the curvature is below a micrometre). The vehicle's fix
/// is first carried to the payload's time stamp along its velocity when the two stamps are
/// within `max_extrapolation` [s] of each other (the vehicle's fix streams faster than the
/// payload's, so the latest is up to one of its periods old; at 3 m/s and 20 ms that is 6 cm,
/// 0.7 deg at 5 m); beyond that, as it is.
Vec3 payload_offset(const GeoFix& vehicle, const GeoFix& payload, double max_extrapolation = 0.2);

/// The load angles of an offset: false (out untouched) unless it is finite, at least
/// `min_length` [m] long and below the vehicle (n_z > 0: a swing below 90 deg; a slack or
/// grounded payload says nothing about the swing). Rates are not set (zero).
bool load_angles_from_offset(const Vec3& r_N, double min_length, LoadAngles& out);

}  // namespace slung::flight
