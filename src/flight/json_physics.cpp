#include "slung/flight/json_physics.hpp"

#include <arpa/inet.h>
#include <netinet/in.h>
#include <sys/socket.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <csignal>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <optional>

#include "slung/flight/bridge.hpp"
#include "slung/io/atomic_file.hpp"
#include "slung/io/run_job.hpp"
#include "slung/io/scenario_yaml.hpp"
#include "slung/model/attitude.hpp"
#include "slung/sim/config.hpp"

namespace slung::flight {
namespace {

std::uint16_t get16(const std::uint8_t* p) {
  return static_cast<std::uint16_t>(p[0] | (p[1] << 8));
}
std::uint32_t get32(const std::uint8_t* p) {
  return static_cast<std::uint32_t>(p[0]) | (static_cast<std::uint32_t>(p[1]) << 8) |
         (static_cast<std::uint32_t>(p[2]) << 16) | (static_cast<std::uint32_t>(p[3]) << 24);
}
void put16(std::uint8_t* p, std::uint16_t v) {
  p[0] = static_cast<std::uint8_t>(v & 0xFF);
  p[1] = static_cast<std::uint8_t>(v >> 8);
}
void put32(std::uint8_t* p, std::uint32_t v) {
  for (int i = 0; i < 4; ++i) p[i] = static_cast<std::uint8_t>((v >> (8 * i)) & 0xFF);
}

volatile std::sig_atomic_t g_physics_stop = 0;
void on_physics_signal(int) { g_physics_stop = 1; }

}  // namespace

bool parse_servo_packet(const std::uint8_t* data, std::size_t size, ServoPacket& out) {
  if (data == nullptr || size < 8) return false;
  const std::uint16_t magic = get16(data);
  int channels = 0;
  if (magic == kServoMagic16 && size == kServoPacket16Size) channels = 16;
  if (magic == kServoMagic32 && size == kServoPacket32Size) channels = 32;
  if (channels == 0) return false;
  const std::uint16_t rate = get16(data + 2);
  if (rate == 0) return false;
  out = ServoPacket{};
  out.frame_rate = rate;
  out.frame_count = get32(data + 4);
  out.channels = channels;
  for (int i = 0; i < channels; ++i)
    out.pwm[static_cast<std::size_t>(i)] = get16(data + 8 + 2 * static_cast<std::size_t>(i));
  return true;
}

std::size_t pack_servo_packet(const ServoPacket& packet, std::uint8_t* out, std::size_t capacity) {
  const bool wide = packet.channels == 32;
  const std::size_t size = wide ? kServoPacket32Size : kServoPacket16Size;
  if (out == nullptr || capacity < size) return 0;
  put16(out, wide ? kServoMagic32 : kServoMagic16);
  put16(out + 2, packet.frame_rate);
  put32(out + 4, packet.frame_count);
  const int n = wide ? 32 : 16;
  for (int i = 0; i < n; ++i)
    put16(out + 8 + 2 * static_cast<std::size_t>(i), packet.pwm[static_cast<std::size_t>(i)]);
  return size;
}

std::size_t format_physics_state(const PhysicsState& s, char* out, std::size_t capacity) {
  const Eigen::Quaterniond q = s.q_NB.normalized();
  if (!std::isfinite(s.timestamp) || !s.gyro_B.allFinite() || !s.accel_B.allFinite() ||
      !s.p_N.allFinite() || !s.v_N.allFinite() || !q.coeffs().allFinite() || out == nullptr)
    return 0;
  // SITL's reader: "key":[a, b, c] read by sscanf after the key and two characters, so no
  // space after the colon; a line of its own between two newlines
  const int n = std::snprintf(
      out, capacity,
      "\n{\"timestamp\":%.9g,\"imu\":{\"gyro\":[%.9g,%.9g,%.9g],\"accel_body\":[%.9g,%.9g,%.9g]},"
      "\"position\":[%.9g,%.9g,%.9g],\"velocity\":[%.9g,%.9g,%.9g],"
      "\"quaternion\":[%.9g,%.9g,%.9g,%.9g]}\n",
      s.timestamp, s.gyro_B.x(), s.gyro_B.y(), s.gyro_B.z(), s.accel_B.x(), s.accel_B.y(),
      s.accel_B.z(), s.p_N.x(), s.p_N.y(), s.p_N.z(), s.v_N.x(), s.v_N.y(), s.v_N.z(), q.w(), q.x(),
      q.y(), q.z());
  if (n <= 0 || static_cast<std::size_t>(n) >= capacity) return 0;
  return static_cast<std::size_t>(n);
}

namespace {

// physics.csv (options.out): a row each 1/50 s of the simulated time, written as the session
// goes, in blocks; a disk that fills stops the log, not the physics SITL is flying on. The
// file grows as the session goes and is renamed into place at its end
struct PhysicsLog {
  std::optional<io::AtomicFile> file;
  std::string csv;    // the rows not yet written
  std::string error;  // why physics.csv could not be written (serving goes on)
  long long logged = -1;

  void open(const std::filesystem::path& path) {
    file.emplace(path);
    csv.reserve(1 << 17);
    csv =
        "t_s,p_n_m,p_e_m,p_d_m,v_n_mps,v_e_mps,v_d_mps,roll_rad,pitch_rad,yaw_rad,phi_L_rad,"
        "theta_L_rad,dphi_L_radps,dtheta_L_radps,thrust_1_N,thrust_2_N,thrust_3_N,thrust_4_N,"
        "on_support\n";
  }
  void row(double t, const VehicleModel& vehicle) {
    if (!file || !(std::floor(t * 50.0 + 1e-9) > static_cast<double>(logged))) return;
    logged = static_cast<long long>(std::floor(t * 50.0 + 1e-9));
    const PlantState& x = vehicle.plant();
    const LoadAngles la = load_angles(x);
    const Vec3 rpy = euler_zyx(vehicle.attitude().q_NB);
    const RotorArray& f = vehicle.rotor_thrusts();
    char line[512];
    const int n = std::snprintf(
        line, sizeof line,
        "%.6f,%.6f,%.6f,%.6f,%.6f,%.6f,%.6f,%.6f,%.6f,%.6f,%.6f,%.6f,%.6f,%.6f,%.4f,%.4f,"
        "%.4f,%.4f,%d\n",
        t, x.p_N.x(), x.p_N.y(), x.p_N.z(), x.v_N.x(), x.v_N.y(), x.v_N.z(), rpy.x(), rpy.y(),
        rpy.z(), la.phi, la.theta, la.phi_dot, la.theta_dot, f[0], f[1], f[2], f[3],
        vehicle.on_support() ? 1 : 0);
    if (n > 0 && static_cast<std::size_t>(n) < sizeof line)
      csv.append(line, static_cast<std::size_t>(n));
    if (csv.size() >= (1u << 16) && error.empty()) {
      try {
        file->write(csv);
      } catch (const io::WriteError& e) {
        error = e.what();
      }
      csv.clear();
    }
  }
  // the rest written and the file renamed into place; false: it could not be written
  bool finish() {
    if (file && error.empty()) {
      try {
        file->write(csv);
        file->commit();
      } catch (const io::WriteError& e) {
        error = e.what();
      }
    }
    return error.empty();
  }
};

PhysicsState state_now(const VehicleModel& vehicle, double t) {
  PhysicsState st;
  st.timestamp = t;
  const ImuTruth imu = vehicle.imu_truth();
  st.gyro_B = imu.rate_B;
  st.accel_B = imu.specific_force_B;
  st.p_N = vehicle.plant().p_N;
  st.v_N = vehicle.plant().v_N;
  st.q_NB = vehicle.attitude().q_NB;
  return st;
}

}  // namespace

int serve_physics(const Scenario& input, const PhysicsOptions& o, PhysicsReport& report) {
  report = PhysicsReport{};
  std::string host;
  int port = 0;
  parse_udp_address(o.address, o.allow_remote, host, port);
  Scenario s = input;
  s.plant_type = kAttitudeLoopPlant;  // the rigid body (its inertia); the rotors drive it
  const Config config = resolve(s);
  // one plant step per frame: built at the first packet, with the frame's period (SITL's
  // SIM_RATE_HZ), so that the timestamps SITL's clock follows are its own frames'
  VehicleConfig vc = config.vehicle;
  std::optional<VehicleModel> model;
  // the output before serving: a folder that cannot take physics.csv is refused now, not
  // after the session (OutputError)
  PhysicsLog log;
  if (!o.out.empty()) {
    io::prepare_output_directory(o.out);
    // the scenario as served (its --set applied): `slung fly DIR/scenario.yaml` then flies
    // the vehicle this physics simulates, with no second list of overrides to keep equal
    io::write_file(std::filesystem::path(o.out) / "scenario.yaml", io::scenario_to_yaml(input));
    log.open(std::filesystem::path(o.out) / "physics.csv");
  }
  const int fd = socket(AF_INET, SOCK_DGRAM, 0);
  if (fd < 0) return 2;
  sockaddr_in a{};
  a.sin_family = AF_INET;
  a.sin_port = htons(static_cast<std::uint16_t>(port));
  if (inet_pton(AF_INET, host.c_str(), &a.sin_addr) != 1 ||
      ::bind(fd, reinterpret_cast<sockaddr*>(&a), sizeof a) != 0) {
    close(fd);
    return 2;
  }
  if (o.listening) o.listening();
  timeval tv{0, 100000};  // wake every 0.1 s for signals and the idle timeout
  setsockopt(fd, SOL_SOCKET, SO_RCVTIMEO, &tv, sizeof tv);
  for (int sig : {SIGINT, SIGTERM, SIGHUP, SIGQUIT}) std::signal(sig, on_physics_signal);
  g_physics_stop = 0;

  double t = 0.0;
  std::uint32_t last_frame = 0;
  char reply[1024];
  std::size_t reply_size = 0;
  std::uint8_t buf[256];
  auto last_packet = std::chrono::steady_clock::now();
  // the client: the first sender of a servo packet. Others are ignored and counted, so that
  // a second local program cannot reset or drive the vehicle mid-flight; another sender is
  // taken only once the client has been silent for kClientSilence [s] (SITL restarted)
  constexpr double kClientSilence = 3.0;
  sockaddr_in client{};
  bool have_client = false;
  while (!g_physics_stop) {
    if (o.duration > 0.0 && t >= o.duration) break;
    sockaddr_in from{};
    socklen_t len = sizeof from;
    const ssize_t got = recvfrom(fd, buf, sizeof buf, 0, reinterpret_cast<sockaddr*>(&from), &len);
    const auto now = std::chrono::steady_clock::now();
    if (got <= 0) {
      if (o.idle_timeout > 0.0 &&
          std::chrono::duration<double>(now - last_packet).count() > o.idle_timeout)
        break;
      continue;
    }
    ServoPacket pkt;
    if (!parse_servo_packet(buf, static_cast<std::size_t>(got), pkt) || pkt.frame_rate < 50 ||
        pkt.frame_rate > 10000) {
      ++report.refused;
      continue;
    }
    const bool same = have_client && from.sin_addr.s_addr == client.sin_addr.s_addr &&
                      from.sin_port == client.sin_port;
    if (have_client && !same &&
        std::chrono::duration<double>(now - last_packet).count() <= kClientSilence) {
      ++report.ignored;
      continue;
    }
    if (!same) {
      client = from;
      have_client = true;
    }
    last_packet = now;
    if (model && pkt.frame_count == last_frame) {
      ++report.repeats;  // SITL resent its servos: the same state again
    } else {
      const double dt = 1.0 / static_cast<double>(pkt.frame_rate);
      if (model && pkt.frame_count < last_frame) {  // SITL restarted
        ++report.restarts;
        model.reset();
        t = 0.0;
      }
      if (!model) {  // built with the first frame's rate, at the scenario's start
        vc.plant_period = dt;
        model.emplace(vc);
      }
      VehicleModel& vehicle = *model;
      // a later change of rate: as many of the first rate's steps as fit the frame
      const double period = vehicle.config().plant_period;
      const int steps = std::max(1, static_cast<int>(std::lround(dt / period)));
      RotorArray pwm{};
      for (std::size_t i = 0; i < pwm.size(); ++i) pwm[i] = pkt.pwm[i];
      vehicle.advance_rotors(pwm, steps);
      t += period * steps;
      ++report.frames;
      if (!vehicle.on_support()) report.lifted_off = true;
      log.row(t, vehicle);
      reply_size = format_physics_state(state_now(vehicle, t), reply, sizeof reply);
      last_frame = pkt.frame_count;
    }
    if (reply_size > 0)
      sendto(fd, reply, reply_size, 0, reinterpret_cast<const sockaddr*>(&from), len);
  }
  close(fd);
  report.time = t;
  if (!log.finish()) {
    report.csv_error = log.error;
    return 1;
  }
  return report.frames == 0 ? 3 : 0;  // served nothing: no SITL ever sent a usable packet
}

}  // namespace slung::flight
