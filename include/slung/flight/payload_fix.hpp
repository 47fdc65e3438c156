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
/// radius; over a cable's few metres the curvature is below a micrometre), into r_N. The
/// vehicle's fix is first carried to the payload's time stamp along its velocity (the
/// vehicle's fix streams faster than the payload's, so the latest is up to one of its
/// periods old; at 3 m/s and 20 ms that is 6 cm, 0.7 deg at 5 m). The two stamps must be on
/// one clock (ArduPilot's simulated payload stamps with the vehicle's boot time; a separate
/// payload receiver must stamp on the vehicle's clock). false, r_N untouched, when they are
/// more than `max_extrapolation` [s] apart: so old a fix says where the vehicle was.
bool payload_offset(const GeoFix& vehicle, const GeoFix& payload, double max_extrapolation,
                    Vec3& r_N);

/// The load angles of an offset: false (out untouched) unless it is finite, between
/// `min_length` and `max_length` [m] long (a taut cable of the configured length, give or
/// take) and below the vehicle (n_z > 0: a swing below 90 deg; a slack or grounded payload
/// says nothing about the swing). Rates are not set (zero).
bool load_angles_from_offset(const Vec3& r_N, double min_length, double max_length,
                             LoadAngles& out);

}  // namespace slung::flight
