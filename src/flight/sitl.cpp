// slung sitl: slung's VehicleModel behind a MAVLink endpoint that answers like the autopilot
// of flight.autopilot for the messages fly uses.

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <thread>

#include "link.hpp"
#include "signals.hpp"
#include "slung/core/math.hpp"
#include "slung/flight/bridge.hpp"
#include "slung/flight/dialect.hpp"
#include "slung/io/mavlink.hpp"
#include "slung/io/run_job.hpp"
#include "slung/io/scenario_yaml.hpp"
#include "slung/sim/simulator.hpp"
#include "transport.hpp"

namespace slung::flight {
namespace {

namespace mv = slung::mavlink;

// a set-point this vehicle (1/1) applies: addressed to it, attitude and thrust given and body
// rates ignored (type_mask 0x07, the only form it serves), every number finite, q a rotation
bool acceptable_setpoint(const mv::SetAttitudeTarget& m) {
  if (m.target_system != 1 || (m.target_component != 1 && m.target_component != 0)) return false;
  if ((m.type_mask & 0xC7) != 0x07) return false;
  double norm2 = 0.0;
  for (float c : m.q) {
    if (!std::isfinite(c)) return false;
    norm2 += static_cast<double>(c) * static_cast<double>(c);
  }
  return std::isfinite(m.thrust) && norm2 > 0.25 && norm2 < 2.25;
}

// the companion computer's side as the vehicle sees it: the latest acceptable set-point
struct SetpointIn {
  AttitudeSetpoint sp;
  double last = -1e9, first = -1e9;  // [s] when the latest and the first arrived
  std::size_t refused = 0;  // not applied: not for us, not finite, or a type_mask not served
};

// what the companion computer sent: at most kSitlReadBudget bytes a step, so that a flooding
// client cannot stop the vehicle's clock
void read_setpoints(Socket& udp, mv::Parser& parser, double k_f, double t, SetpointIn& in) {
  constexpr std::size_t kSitlReadBudget = 32768;
  std::uint8_t rx[2048];
  std::size_t read = 0;
  for (ssize_t n; read < kSitlReadBudget && (n = udp.recv(rx, sizeof rx)) > 0;
       read += static_cast<std::size_t>(n))
    for (ssize_t i = 0; i < n; ++i)
      for (bool got = parser.push(rx[i]); got; got = parser.poll()) {
        if (parser.frame().msgid != mv::SetAttitudeTarget::kId) continue;
        mv::SetAttitudeTarget m;
        mv::unpack(parser.frame().payload.data(), m);
        if (!acceptable_setpoint(m)) {
          ++in.refused;
          continue;
        }
        const Eigen::Quaterniond q(m.q[0], m.q[1], m.q[2], m.q[3]);
        const Vec3 rpy = euler_zyx(q.normalized());
        in.sp.roll = rpy.x();
        in.sp.pitch = rpy.y();
        in.sp.yaw = rpy.z();
        in.sp.thrust = std::clamp(static_cast<double>(m.thrust), 0.0, 1.0);
        in.sp.thrust_force = in.sp.thrust * k_f;
        if (in.first < -1e8) in.first = t;
        in.last = t;
      }
}

// the state out: position and velocity, attitude, the load encoders (load_sensor), and the
// IMU as the autopilot streams it (HIGHRES_IMU: the specific force averaged over the last
// step and the body rates, body FRD)
void send_state(Socket& udp, std::uint8_t& seq, const VehicleModel& vehicle, double t,
                bool load_sensor) {
  const PlantState& x = vehicle.plant();
  const Vec3 rpy = euler_zyx(vehicle.attitude().q_NB);
  const Vec3& w = vehicle.attitude().omega_B;
  const auto ms = static_cast<std::uint32_t>(t * 1000.0);
  send_msg(udp,
           mv::LocalPositionNed{ms, static_cast<float>(x.p_N.x()), static_cast<float>(x.p_N.y()),
                                static_cast<float>(x.p_N.z()), static_cast<float>(x.v_N.x()),
                                static_cast<float>(x.v_N.y()), static_cast<float>(x.v_N.z())},
           seq, 1, 1);
  send_msg(udp,
           mv::Attitude{ms, static_cast<float>(rpy.x()), static_cast<float>(rpy.y()),
                        static_cast<float>(rpy.z()), static_cast<float>(w.x()),
                        static_cast<float>(w.y()), static_cast<float>(w.z())},
           seq, 1, 1);
  const auto us = static_cast<std::uint64_t>(std::llround(t * 1e6));
  if (load_sensor) {
    const LoadAngles a = load_angles(x);
    mv::DebugVect enc;
    enc.time_usec = us;
    enc.x = static_cast<float>(a.phi);
    enc.y = static_cast<float>(a.theta);
    std::copy_n("LOAD_ANG", 8, enc.name.begin());
    send_msg(udp, enc, seq, 1, 1);
  }
  const ImuTruth imu = vehicle.imu_truth();
  mv::HighresImu hi;
  hi.time_usec = us;
  hi.xacc = static_cast<float>(imu.specific_force_B.x());
  hi.yacc = static_cast<float>(imu.specific_force_B.y());
  hi.zacc = static_cast<float>(imu.specific_force_B.z());
  hi.xgyro = static_cast<float>(imu.rate_B.x());
  hi.ygyro = static_cast<float>(imu.rate_B.y());
  hi.zgyro = static_cast<float>(imu.rate_B.z());
  hi.fields_updated = 0x3F;
  send_msg(udp, hi, seq, 1, 1);
}

}  // namespace

int sitl(const Scenario& input, const BridgeOptions& o) {
  std::string host;
  int port = 0;
  parse_udp_address(o.address, o.allow_remote, host, port);
  Scenario s = input;
  s.plant_type = kAttitudeLoopPlant;  // set-points in, attitude loop out
  const Config config = resolve(s);
  Socket udp;
  if (!udp.open(host, port, true)) throw io::OutputError(o.address + ": cannot listen there");
  udp.has_peer = false;
  const double dt = config.control_period;
  const int substeps = config.vehicle.substeps;
  VehicleModel vehicle(config.vehicle);
  const double k_f = thrust_coefficient(config.controller.attitude);
  AttitudeSetpoint hover;
  hover.yaw = s.yaw;
  hover.thrust_force = s.system.total_mass() * s.system.gravity;
  SetpointIn in{hover};
  const Effective e = effective(input, o);
  const auto dialect = make_dialect(input.flight.autopilot, e.mode);
  bool commandable = dialect->sitl_commandable_at_start();
  catch_signals();
  const double duration = (o.duration > 0 ? o.duration : s.simulation.duration) + 5.0;
  std::uint8_t seq = 0;
  mv::Parser parser;
  const auto t0 = Clock::now();
  for (std::size_t k = 0; !g_stop && static_cast<double>(k) * dt < duration; ++k) {
    const double t = static_cast<double>(k) * dt;
    std::this_thread::sleep_until(t0 + std::chrono::duration_cast<Clock::duration>(
                                           std::chrono::duration<double>(t / o.speedup)));
    read_setpoints(udp, parser, k_f, t, in);
    // before the first set-point the vehicle holds its position (GUIDED's position hold);
    // once set-points stop for 1 s, it holds level at hover thrust (GUIDED's attitude timeout)
    // (PX4: the operator switches to OFFBOARD once set-points have streamed for 1 s)
    if (!commandable && in.first > -1e8 && t - in.first >= 1.0) commandable = true;
    if (commandable && in.last > -1e8)
      vehicle.advance(Vec3::Zero(), t - in.last > 1.0 ? hover : in.sp, substeps);
    send_state(udp, seq, vehicle, t, o.load_sensor);
    if (k % steps_per_second(s.simulation.control_rate) == 0)
      send_msg(udp, dialect->sitl_heartbeat(commandable), seq, 1, 1);
  }
  if (in.refused > 0 || udp.ignored > 0)
    std::fprintf(stderr, "sitl: refused %zu set-points, ignored %zu datagrams from other clients\n",
                 in.refused, udp.ignored);
  return 0;
}

}  // namespace slung::flight
