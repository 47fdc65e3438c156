// slung as ArduPilot SITL's physics (issue 16): the rotor model against hand-computed
// values and identities, the launch support and the free swing on the rotors, and the JSON
// interface's packets against ArduPilot's documented formats and its own reader's rules.
#include "slung/flight/json_physics.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <cstring>
#include <numbers>
#include <vector>

#include "slung/model/rotors.hpp"
#include "slung/sim/config.hpp"
#include "slung/sim/simulator.hpp"

namespace slung {
namespace {

TEST(Rotors, ThrustCurveAndItsInverse) {
  const RotorParams p;
  EXPECT_EQ(rotor_thrust(1000.0, p), 0.0);
  EXPECT_DOUBLE_EQ(rotor_thrust(2000.0, p), p.max_thrust);
  // u = 0.5: max ((1 - 0.65) 0.5 + 0.65 0.25) = 15 * 0.3375
  EXPECT_NEAR(rotor_thrust(1500.0, p), 15.0 * 0.3375, 1e-12);
  EXPECT_EQ(rotor_thrust(900.0, p), 0.0);  // clamped
  EXPECT_DOUBLE_EQ(rotor_thrust(2500.0, p), p.max_thrust);
  EXPECT_EQ(rotor_thrust(std::nan(""), p), 0.0);
  for (double pwm = 1000.0; pwm <= 2000.0; pwm += 50.0)
    EXPECT_NEAR(rotor_pwm(rotor_thrust(pwm, p), p), pwm, 1e-9) << pwm;
}

TEST(Rotors, ArduPilotsQuadXTurnsTheWayItsMixerExpects) {
  // AP_MotorsMatrix quad X: motor 1 front right (CCW), 2 back left (CCW), 3 front left (CW),
  // 4 back right (CW). Roll right (+x) from the left motors, pitch up (+y) from the front
  // ones, yaw right (+z, NED) from the CCW ones; equal thrusts: no torque.
  const RotorParams p;
  double thrust = 0.0;
  Vec3 tau;
  rotor_wrench({5.0, 5.0, 5.0, 5.0}, p, thrust, tau);
  EXPECT_DOUBLE_EQ(thrust, 20.0);
  EXPECT_NEAR(tau.norm(), 0.0, 1e-12);
  const double lever = p.arm_length * std::numbers::sqrt2 / 2.0;  // at 45 deg
  rotor_wrench({0.0, 1.0, 1.0, 0.0}, p, thrust, tau);             // the left motors
  EXPECT_NEAR(tau.x(), 2.0 * lever, 1e-12);
  EXPECT_NEAR(tau.y(), 0.0, 1e-12);
  rotor_wrench({1.0, 0.0, 1.0, 0.0}, p, thrust, tau);  // the front motors
  EXPECT_NEAR(tau.y(), 2.0 * lever, 1e-12);
  EXPECT_NEAR(tau.x(), 0.0, 1e-12);
  rotor_wrench({1.0, 1.0, 0.0, 0.0}, p, thrust, tau);  // the CCW motors
  EXPECT_NEAR(tau.z(), 2.0 * p.yaw_moment, 1e-12);
  EXPECT_NEAR(tau.head<2>().norm(), 0.0, 1e-12);
}

TEST(Rotors, TheLagIsFirstOrder) {
  RotorParams p;
  RotorArray thrusts{};
  const RotorArray pwm = {2000.0, 2000.0, 2000.0, 2000.0};
  for (int k = 0; k < 30; ++k) rotor_update(thrusts, pwm, p, 0.001);  // one time constant
  EXPECT_NEAR(thrusts[0], p.max_thrust * (1.0 - std::exp(-1.0)), 1e-9);
  p.time_constant = 0.0;
  rotor_update(thrusts, {1000.0, 1000.0, 1000.0, 1000.0}, p, 0.001);
  EXPECT_EQ(thrusts[3], 0.0);
}

VehicleConfig vehicle_config() {
  Scenario s;
  s.plant_type = kAttitudeLoopPlant;
  return resolve(s).vehicle;
}

// Below the total weight the vehicle stays on its support, still and level, and the IMU
// reads -g; at the hover PWM plus a little it lifts off and climbs; a level hover at the
// hover PWM then holds the height (the thrust equals the weight: to first order in dt).
TEST(Rotors, TheVehicleRestsOnItsSupportUntilTheMotorsLiftIt) {
  const VehicleConfig c = vehicle_config();
  VehicleModel v(c);
  const double hover = rotor_pwm(c.system.total_mass() * c.system.gravity / 4.0, c.rotors);
  const Vec3 p0 = v.plant().p_N;
  const double below = rotor_pwm(0.95 * c.system.total_mass() * c.system.gravity / 4.0, c.rotors);
  for (int k = 0; k < 500; ++k) v.advance_rotors({below, below, below, below}, 1);
  EXPECT_TRUE(v.on_support());
  EXPECT_EQ((v.plant().p_N - p0).norm(), 0.0);
  EXPECT_NEAR(v.imu_truth().specific_force_B.z(), -c.system.gravity, 1e-12);
  const double above = rotor_pwm(1.05 * c.system.total_mass() * c.system.gravity / 4.0, c.rotors);
  for (int k = 0; k < 500; ++k) v.advance_rotors({above, above, above, above}, 1);
  EXPECT_FALSE(v.on_support());
  EXPECT_LT(v.plant().p_N.z(), p0.z() - 0.01);   // climbing (up is -z)
  EXPECT_NEAR(v.plant().p_N.x(), p0.x(), 1e-9);  // straight up: equal motors, no torque
  // hover thrust: no more acceleration once the motors' lag (30 ms) has settled (200 ms)
  for (int k = 0; k < 200; ++k) v.advance_rotors({hover, hover, hover, hover}, 1);
  const double vz = v.plant().v_N.z();
  for (int k = 0; k < 1000; ++k) v.advance_rotors({hover, hover, hover, hover}, 1);
  EXPECT_NEAR(v.plant().v_N.z(), vz, 1e-4);
  // bad PWM (NaN) is no thrust, and the state stays finite
  for (int k = 0; k < 100; ++k) v.advance_rotors({std::nan(""), hover, hover, hover}, 1);
  EXPECT_TRUE(v.plant().p_N.allFinite() && v.attitude().q_NB.coeffs().allFinite());
}

// A level hover on the rotors with the load released from 5 deg: the load swings at the
// pendulum-on-a-free-UAV frequency w^2 = g (1 + m_L / m_c) / L (the UAV is free to move
// under constant thrust: eqs. (12)-(19) linearized), period 3.920 s for 0.25 kg on 4.2 m.
TEST(Rotors, TheLoadSwingsAtTheCoupledPendulumsPeriodInAHover) {
  VehicleConfig c = vehicle_config();
  c.initial.load.phi = 5.0 * std::numbers::pi / 180.0;
  c.wind = WindFieldParams{};  // still air, no gusts
  c.system.load.damping = 0.0;
  VehicleModel v(c);
  const double weight = c.system.total_mass() * c.system.gravity;
  const double hover = rotor_pwm(weight / 4.0, c.rotors);
  // lift off first (hover PWM is exactly the weight: a hair more starts it)
  v.advance_rotors({hover + 1.0, hover + 1.0, hover + 1.0, hover + 1.0}, 500);
  ASSERT_FALSE(v.on_support());
  double prev_phi = load_angles(v.plant()).phi;
  std::vector<double> crossings;
  for (int k = 0; k < 20000; ++k) {
    v.advance_rotors({hover, hover, hover, hover}, 1);
    const double phi = load_angles(v.plant()).phi;
    if (prev_phi < 0.0 && phi >= 0.0) crossings.push_back((k + 1.0) * c.plant_period);
    prev_phi = phi;
  }
  ASSERT_GE(crossings.size(), 4u);
  const double period =
      (crossings.back() - crossings.front()) / static_cast<double>(crossings.size() - 1);
  const double expected =
      2.0 * std::numbers::pi /
      std::sqrt(c.system.gravity * (1.0 + c.system.load.mass / c.system.vehicle.mass) /
                c.system.load.length);
  // within 0.5 % (measured: 3.9217 s against 3.9199 s, 0.05 %): the small-angle formula
  // against a 5 deg swing, and the UAV's attitude free (no torque)
  EXPECT_NEAR(period, expected, 0.005 * expected);
  std::printf("free swing on the rotors: period %.4f s, expected %.4f s\n", period, expected);
}

// With the motors off (PWM at its minimum, no lag) the vehicle and its swinging load fall
// freely: no force but gravity acts on the pair (still air, no joint damping), so the
// mechanical energy, kinetic plus potential of both bodies, is kept. Over 2 s of fall
// (about 20 m) with a 10 deg swing released in a hover it is kept to round-off (measured:
// 3e-12 J of the 529 J gained); the bound, 1e-9 of that, leaves room for another compiler's
// rounding, while a force left acting (a thrust of 0.1 N over the 20 m: 2 J) fails it.
TEST(Rotors, WithTheMotorsOffTheEnergyIsKept) {
  VehicleConfig c = vehicle_config();
  c.initial.load.theta = 10.0 * std::numbers::pi / 180.0;
  c.wind = WindFieldParams{};
  c.system.load.damping = 0.0;
  c.rotors.time_constant = 0.0;
  VehicleModel v(c);
  const double weight = c.system.total_mass() * c.system.gravity;
  const double hover = rotor_pwm(weight / 4.0, c.rotors);
  v.advance_rotors({hover + 1.0, hover + 1.0, hover + 1.0, hover + 1.0}, 500);
  ASSERT_FALSE(v.on_support());
  const double mc = c.system.vehicle.mass, ml = c.system.load.mass, L = c.system.load.length;
  const double g = c.system.gravity;
  auto energy = [&] {
    const PlantState& x = v.plant();
    const Vec3 v_load = x.v_N + L * x.n_dot_N;
    const Vec3 p_load = x.p_N + L * x.n_N;
    // NED: the height is -z, so the potential energy is -m g z
    return 0.5 * mc * x.v_N.squaredNorm() + 0.5 * ml * v_load.squaredNorm() -
           g * (mc * x.p_N.z() + ml * p_load.z());
  };
  const double off = c.rotors.pwm_min;
  const double e0 = energy(), z0 = v.plant().p_N.z();
  double worst = 0.0;
  for (int k = 0; k < 2000; ++k) {
    v.advance_rotors({off, off, off, off}, 1);
    worst = std::max(worst, std::abs(energy() - e0));
  }
  const double fallen = v.plant().p_N.z() - z0;
  EXPECT_GT(fallen, 15.0);  // it fell (0.5 g t^2 = 19.6 m, less the hover's small climb)
  const double gained = weight * fallen;
  EXPECT_LT(worst, 1e-9 * gained);
  std::printf("motors off: fell %.2f m, energy kept to %.2e J of %.1f J gained\n", fallen, worst,
              gained);
  // and the load swings on (no restoring force in free fall): its angle keeps changing
  EXPECT_GT(v.plant().n_dot_N.norm(), 1e-3);
}

}  // namespace
}  // namespace slung

namespace slung::flight {
namespace {

TEST(JsonPhysics, ServoPacketsAsArduPilotSendsThem) {
  ServoPacket p;
  p.frame_rate = 1200;
  p.frame_count = 0x01020304u;
  for (int i = 0; i < 16; ++i)
    p.pwm[static_cast<std::size_t>(i)] = static_cast<std::uint16_t>(1000 + i);
  std::uint8_t buf[80];
  ASSERT_EQ(pack_servo_packet(p, buf, sizeof buf), kServoPacket16Size);
  // little-endian, no padding: magic 18458 = 0x481A, rate, count, then the PWMs
  EXPECT_EQ(buf[0], 0x1A);
  EXPECT_EQ(buf[1], 0x48);
  EXPECT_EQ(buf[2], 1200 & 0xFF);
  EXPECT_EQ(buf[4], 0x04);
  EXPECT_EQ(buf[7], 0x01);
  EXPECT_EQ(buf[8], 1000 & 0xFF);
  ServoPacket q;
  ASSERT_TRUE(parse_servo_packet(buf, kServoPacket16Size, q));
  EXPECT_EQ(q.frame_rate, 1200);
  EXPECT_EQ(q.frame_count, 0x01020304u);
  EXPECT_EQ(q.channels, 16);
  EXPECT_EQ(q.pwm[15], 1015);
  EXPECT_EQ(q.pwm[16], 0);
  // the 32-channel packet (SERVO_32_ENABLE): magic 29569, 72 bytes
  p.channels = 32;
  p.pwm[31] = 1999;
  ASSERT_EQ(pack_servo_packet(p, buf, sizeof buf), kServoPacket32Size);
  ASSERT_TRUE(parse_servo_packet(buf, kServoPacket32Size, q));
  EXPECT_EQ(q.channels, 32);
  EXPECT_EQ(q.pwm[31], 1999);
  // refused: a wrong size for the magic, a wrong magic, a zero rate, too short
  EXPECT_FALSE(parse_servo_packet(buf, kServoPacket16Size, q));
  buf[0] = 0;
  EXPECT_FALSE(parse_servo_packet(buf, kServoPacket32Size, q));
  p.channels = 16;
  p.frame_rate = 0;
  pack_servo_packet(p, buf, sizeof buf);
  EXPECT_FALSE(parse_servo_packet(buf, kServoPacket16Size, q));
  EXPECT_FALSE(parse_servo_packet(buf, 4, q));
  EXPECT_EQ(pack_servo_packet(p, buf, 10), 0u);
}

// SITL's reader (SIM_JSON::parse_sensors): find the section, then the key, skip the key and
// two characters, then sscanf "[%f, %f, %f]"; the line between two newlines
bool sitl_reads(const char* text, const char* section, const char* key, int n, double* v) {
  const char* p = std::strstr(text, section);
  if (p == nullptr) return false;
  p += std::strlen(section) + 1;
  p = std::strstr(p, key);
  if (p == nullptr) return false;
  p += std::strlen(key) + 2;
  if (n == 1) return std::sscanf(p, "%lf", v) == 1;
  if (n == 3) return std::sscanf(p, "[%lf, %lf, %lf]", v, v + 1, v + 2) == 3;
  return std::sscanf(p, "[%lf, %lf, %lf, %lf]", v, v + 1, v + 2, v + 3) == 4;
}

TEST(JsonPhysics, TheStateReadsAsSitlsParserReadsIt) {
  PhysicsState s;
  s.timestamp = 12.345678;
  s.gyro_B = Vec3(0.01, -0.02, 0.03);
  s.accel_B = Vec3(0.1, 0.2, -9.81);
  s.p_N = Vec3(1.5, -2.5, -10.0);
  s.v_N = Vec3(0.5, 0.25, -0.125);
  s.q_NB = Eigen::Quaterniond(Eigen::AngleAxisd(0.3, Vec3::UnitZ()));
  char out[1024];
  const std::size_t n = format_physics_state(s, out, sizeof out);
  ASSERT_GT(n, 0u);
  EXPECT_EQ(out[0], '\n');
  EXPECT_EQ(out[n - 1], '\n');
  EXPECT_EQ(std::strchr(out + 1, '\n'), out + n - 1);  // one line
  double v[4];
  ASSERT_TRUE(sitl_reads(out, "", "timestamp", 1, v));
  EXPECT_NEAR(v[0], 12.345678, 1e-6);
  ASSERT_TRUE(sitl_reads(out, "imu", "gyro", 3, v));
  EXPECT_NEAR(v[1], -0.02, 1e-9);
  ASSERT_TRUE(sitl_reads(out, "imu", "accel_body", 3, v));
  EXPECT_NEAR(v[2], -9.81, 1e-9);
  ASSERT_TRUE(sitl_reads(out, "", "position", 3, v));
  EXPECT_NEAR(v[2], -10.0, 1e-9);
  ASSERT_TRUE(sitl_reads(out, "", "velocity", 3, v));
  EXPECT_NEAR(v[2], -0.125, 1e-9);
  ASSERT_TRUE(sitl_reads(out, "", "quaternion", 4, v));
  EXPECT_NEAR(v[0], std::cos(0.15), 1e-9);  // w first
  EXPECT_NEAR(v[3], std::sin(0.15), 1e-9);
  // the nested JSON is valid too (a general parser reads it): balanced braces
  int depth = 0;
  for (std::size_t i = 0; i < n; ++i) depth += out[i] == '{' ? 1 : out[i] == '}' ? -1 : 0;
  EXPECT_EQ(depth, 0);
  // a non-finite number or too small a buffer: nothing
  s.v_N.x() = std::nan("");
  EXPECT_EQ(format_physics_state(s, out, sizeof out), 0u);
  s.v_N.x() = 0.0;
  EXPECT_EQ(format_physics_state(s, out, 40), 0u);
}

}  // namespace
}  // namespace slung::flight
