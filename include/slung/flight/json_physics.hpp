#pragma once
// slung as ArduPilot SITL's physics: `arducopter --model JSON:127.0.0.1` sends the outputs
// of its mixer (the servo packet) to UDP port 9002 and waits, in lockstep, for the state of
// the vehicle in reply (one JSON object per line). slung's vehicle answers: a quad X whose
// motors turn the PWMs into thrust and torque (model/rotors.hpp), the rigid body, the cable
// and load of eqs. (12)-(19), the wind and Dryden gusts of the scenario. ArduPilot then
// runs its own EKF, attitude controller and mixer on slung's physics.
//
// The packet formats are ArduPilot's libraries/SITL/examples/JSON/readme.md (and SIM_JSON):
//   servo packet, little-endian, no padding: uint16 magic (18458: 16 channels; 29569: 32),
//     uint16 frame_rate [Hz], uint32 frame_count, uint16 pwm[16 or 32] [us];
//   state: "\n{...}\n" with timestamp [s], imu.gyro [rad/s, body FRD], imu.accel_body
//     (specific force [m/s^2], body FRD: (0, 0, -g) at rest), position [m, NED],
//     velocity [m/s, NED], quaternion (w, x, y, z, body to NED).
// One state per frame: a new frame_count advances the physics by 1 / frame_rate; the same
// frame_count again (SITL resends after 1 s without a reply) is answered with the same
// state; a lower one (SITL restarted) restarts the physics.

#include <Eigen/Geometry>
#include <array>
#include <cstddef>
#include <cstdint>
#include <functional>
#include <string>

#include "slung/core/types.hpp"
#include "slung/sim/scenario.hpp"
#include "slung/sim/simulator.hpp"

namespace slung::flight {

inline constexpr std::uint16_t kServoMagic16 = 18458;
inline constexpr std::uint16_t kServoMagic32 = 29569;
inline constexpr std::size_t kServoPacket16Size = 40;
inline constexpr std::size_t kServoPacket32Size = 72;

struct ServoPacket {
  std::uint16_t frame_rate = 0;         ///< [Hz]
  std::uint32_t frame_count = 0;        ///< +1 per frame
  int channels = 16;                    ///< 16 or 32
  std::array<std::uint16_t, 32> pwm{};  ///< [us]; channels beyond `channels` are 0
};

/// One datagram as a servo packet: false unless its size and magic agree (16 channels in
/// 40 bytes, 32 in 72) and frame_rate is positive.
bool parse_servo_packet(const std::uint8_t* data, std::size_t size, ServoPacket& out);
/// The datagram of a servo packet (what ArduPilot sends; for tests and peers); returns its
/// size, 0 if it does not fit.
std::size_t pack_servo_packet(const ServoPacket& packet, std::uint8_t* out, std::size_t capacity);

struct PhysicsState {
  double timestamp = 0.0;  ///< [s]
  Vec3 gyro_B = Vec3::Zero();
  Vec3 accel_B = Vec3::Zero();  ///< specific force [m/s^2]
  Vec3 p_N = Vec3::Zero();
  Vec3 v_N = Vec3::Zero();
  Eigen::Quaterniond q_NB = Eigen::Quaterniond::Identity();
};

/// The state as SITL's JSON reader takes it ("\n{...}\n", compact, numbers to 9 digits),
/// into `out`; returns its length, 0 if a number is not finite or it does not fit.
std::size_t format_physics_state(const PhysicsState& state, char* out, std::size_t capacity);

struct PhysicsOptions {
  std::string address = "udp:127.0.0.1:9002";  ///< where to listen, udp:HOST:PORT
  bool allow_remote = false;
  double duration = 0.0;  ///< [s] of simulated time; 0: until a signal
  /// [s] of wall time without a servo packet (from the start, then from the last) ends it;
  /// 0: never
  double idle_timeout = 30.0;
  /// if set, DIR/physics.csv: the true vehicle and load at 50 Hz of simulated time (t, p, v,
  /// roll/pitch/yaw, the load angles and rates, the four thrusts, on the support), written
  /// as the session goes and renamed into place at its end; DIR is checked before serving,
  /// and DIR/scenario.yaml (the scenario as served, overrides applied) is written then, for
  /// `slung fly DIR/scenario.yaml`
  std::string out;
  /// called once the socket is bound, before the first packet is read (a peer may send
  /// from then on)
  std::function<void()> listening;
};

struct PhysicsReport {
  std::size_t frames = 0;    ///< frames advanced
  std::size_t repeats = 0;   ///< servo packets answered again (the same frame_count)
  std::size_t restarts = 0;  ///< frame_count went back: the physics restarted
  std::size_t refused = 0;   ///< datagrams that were no servo packet
  std::size_t ignored = 0;   ///< servo packets from another sender than the client
  std::string csv_error;     ///< why physics.csv could not be written ("" when it was)
  double time = 0.0;         ///< simulated time at the end [s]
  bool lifted_off = false;
};

/// Serve the scenario's vehicle as ArduPilot SITL's physics until duration, idle_timeout or
/// a signal. The client is the first sender of a servo packet; others are ignored (counted)
/// until it has been silent for 3 s. Returns 0; 3 when it served no frame (nothing sent a
/// usable servo packet); 2 when it cannot listen there; 1 when physics.csv could not be written
/// (the report says what it did). Throws io::OutputError before serving when `out` is not a
/// writable folder.
int serve_physics(const Scenario& scenario, const PhysicsOptions& options, PhysicsReport& report);

}  // namespace slung::flight
