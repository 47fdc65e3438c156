// Load angles from the vehicle's and the payload's GNSS fixes (flight/payload_fix.hpp),
// against the cable direction of eqs. (12)-(13) placed by hand.
#include "slung/flight/payload_fix.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <numbers>

namespace slung::flight {
namespace {

constexpr double kR = 6378137.0;
constexpr double kDeg = std::numbers::pi / 180.0;

// a fix `ned` [m] from (lat0, lon0, alt0), by the inverse of the flat-earth offset
GeoFix at(const Vec3& ned, double t = 0.0, const Vec3& v = Vec3::Zero()) {
  const double lat0 = -35.3632621, lon0 = 149.1652374, alt0 = 584.0;
  GeoFix f;
  f.lat_deg = lat0 + ned.x() / kR / kDeg;
  f.lon_deg = lon0 + ned.y() / (kR * std::cos(lat0 * kDeg)) / kDeg;
  f.alt_m = alt0 - ned.z();
  f.v_N = v;
  f.t_s = t;
  return f;
}

TEST(PayloadFix, TheOffsetOfTwoFixesIsTheCable) {
  // 4.2 m of cable at phi_L, theta_L below a vehicle 50 m from the fixes' origin. The fixes
  // are placed on the origin's flat earth (its latitude's cosine), the offset is read on the
  // pair's own (their mean latitude's): the two differ by about 50 m x 4.2 m x tan(lat) / R
  // = 2e-5 m (lat -35 deg), which bounds the offset's error; over 4.2 m that is 5e-6 rad
  for (double phi : {-0.6, 0.0, 0.3}) {
    for (double theta : {-0.4, 0.0, 0.5}) {
      const Vec3 n = cable_direction(phi, theta);
      const Vec3 uav(30.0, -40.0, -10.0);
      Vec3 r;
      ASSERT_TRUE(payload_offset(at(uav), at(uav + 4.2 * n), 0.2, r));
      EXPECT_NEAR((r - 4.2 * n).norm(), 0.0, 2e-5);
      LoadAngles a;
      ASSERT_TRUE(load_angles_from_offset(r, 3.0, 5.0, a));
      EXPECT_NEAR(a.phi, phi, 5e-6);
      EXPECT_NEAR(a.theta, theta, 5e-6);
      // and the angles of the exact direction are eqs. (12)-(13)'s, to rounding
      LoadAngles exact;
      ASSERT_TRUE(load_angles_from_offset(4.2 * n, 3.0, 5.0, exact));
      EXPECT_NEAR(exact.phi, phi, 1e-12);
      EXPECT_NEAR(exact.theta, theta, 1e-12);
    }
  }
}

TEST(PayloadFix, TheVehiclesFixIsCarriedToThePayloadsStamp) {
  // the vehicle's fix 40 ms older than the payload's, moving 3 m/s north: at the payload's
  // stamp it is 0.12 m further north, and the offset is the cable's, not 0.12 m more
  const Vec3 v(3.0, 0.0, 0.0), n = cable_direction(0.0, 0.2);
  const Vec3 uav_then(0.0, 0.0, -10.0), uav_now = uav_then + 0.04 * v;
  Vec3 r;
  ASSERT_TRUE(payload_offset(at(uav_then, 1.00, v), at(uav_now + 5.0 * n, 1.04), 0.2, r));
  EXPECT_NEAR((r - 5.0 * n).norm(), 0.0, 1e-6);  // 10 m from the origin: 1e-6 m (see above)
  // the payload's fix older than the vehicle's works the same way (carried back)
  ASSERT_TRUE(payload_offset(at(uav_now, 1.04, v), at(uav_then + 5.0 * n, 1.00), 0.2, r));
  EXPECT_NEAR((r - 5.0 * n).norm(), 0.0, 1e-6);
  // beyond the limit (0.2 s) the pair is refused, r untouched: so old a fix says where the
  // vehicle was (0.5 s at 3 m/s is 1.5 m, 17 deg on this cable)
  const Vec3 before = r;
  EXPECT_FALSE(payload_offset(at(uav_then, 1.0, v), at(uav_then + 5.0 * n, 1.5), 0.2, r));
  EXPECT_FALSE(payload_offset(at(uav_then, 1.5, v), at(uav_then + 5.0 * n, 1.0), 0.2, r));
  EXPECT_EQ(r, before);
}

TEST(PayloadFix, NoAnglesFromASlackOrFarOrRaisedOrNonFiniteOffset) {
  LoadAngles a;
  a.phi = 7.0;
  // a 4 m cable, taken within 3..5 m
  EXPECT_FALSE(load_angles_from_offset(Vec3(0.1, 0.0, 2.9), 3.0, 5.0, a));   // slack
  EXPECT_FALSE(load_angles_from_offset(Vec3(0.0, 0.0, 5.1), 3.0, 5.0, a));   // too far: a bad fix
  EXPECT_FALSE(load_angles_from_offset(Vec3(3.0, 0.0, 1e6), 3.0, 5.0, a));   // 1000 km off
  EXPECT_FALSE(load_angles_from_offset(Vec3(3.0, 0.0, -1.0), 3.0, 5.0, a));  // above the vehicle
  EXPECT_FALSE(load_angles_from_offset(Vec3(4.0, 0.0, 0.0), 3.0, 5.0, a));   // level: 90 deg
  EXPECT_FALSE(load_angles_from_offset(Vec3(NAN, 0.0, 4.0), 3.0, 5.0, a));
  EXPECT_FALSE(load_angles_from_offset(Vec3(0.0, 0.0, INFINITY), 3.0, 5.0, a));
  EXPECT_EQ(a.phi, 7.0);  // untouched
  EXPECT_TRUE(load_angles_from_offset(Vec3(0.0, 0.0, 4.0), 3.0, 5.0, a));
  EXPECT_EQ(a.phi, 0.0);
}

}  // namespace
}  // namespace slung::flight
