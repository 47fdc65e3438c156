// The C++ side of the node-mavlink peer test (tests/validation/test_mavlink_peer.py):
//   mavlink_peer send PORT        send the reference messages to 127.0.0.1:PORT over UDP
//   mavlink_peer recv PORT COUNT  print the first COUNT decoded messages as JSON lines

#include <arpa/inet.h>
#include <netinet/in.h>
#include <sys/socket.h>
#include <unistd.h>

#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <string>

#include "slung/io/mavlink.hpp"

using namespace slung::mavlink;

namespace {

sockaddr_in loopback(int port) {
  sockaddr_in a{};
  a.sin_family = AF_INET;
  a.sin_port = htons(static_cast<std::uint16_t>(port));
  a.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
  return a;
}

template <std::size_t N>
void set(std::array<char, N>& a, const char* s) {
  std::strncpy(a.data(), s, N);
}

template <std::size_t N>
std::string str(const std::array<char, N>& a) {
  return std::string(a.data(), strnlen(a.data(), N));
}

std::string f(float v) {
  char b[32];
  std::snprintf(b, sizeof b, "%.9g", static_cast<double>(v));
  return b;
}

template <std::size_t N>
std::string arr(const std::array<float, N>& a) {
  std::string s = "[";
  for (std::size_t i = 0; i < N; ++i) s += (i ? "," : "") + f(a[i]);
  return s + "]";
}

int send_all(int port) {
  const int fd = socket(AF_INET, SOCK_DGRAM, 0);
  const sockaddr_in to = loopback(port);
  std::uint8_t buf[kMaxFrame];
  std::uint8_t seq = 0;
  auto out = [&](std::size_t n) {
    sendto(fd, buf, n, 0, reinterpret_cast<const sockaddr*>(&to), sizeof to);
    usleep(2000);
  };
  out(encode(Heartbeat{4, 2, 3, 81, 4, 3}, seq++, 1, 1, buf));
  out(encode(Attitude{1000, 0.25f, -0.5f, 1.5f, 0.125f, -0.0625f, 2.0f}, seq++, 1, 1, buf));
  out(encode(LocalPositionNed{2000, 1.5f, -2.25f, -10.0f, 0.5f, 0.75f, -0.125f}, seq++, 1, 1, buf));
  SetAttitudeTarget s;
  s.time_boot_ms = 3000;
  s.q = {0.5f, 0.5f, 0.5f, 0.5f};
  s.thrust = 0.625f;
  s.target_system = 1;
  s.target_component = 1;
  s.type_mask = 7;
  out(encode(s, seq++, 1, 1, buf));
  AttitudeTarget t;
  t.time_boot_ms = 4000;
  t.q = {0.5f, -0.5f, 0.5f, -0.5f};
  t.body_roll_rate = 0.25f;
  t.body_pitch_rate = 0.5f;
  t.body_yaw_rate = 0.75f;
  t.thrust = 0.375f;
  t.type_mask = 7;
  out(encode(t, seq++, 1, 1, buf));
  CommandLong c;
  c.param = {0.5f, 1.0f, 1.5f, 2.0f, 2.5f, 3.0f, 3.5f};
  c.command = 400;
  c.target_system = 1;
  c.target_component = 1;
  out(encode(c, seq++, 1, 1, buf));
  out(encode(CommandAck{400, 0, 100, -5, 255, 190}, seq++, 1, 1, buf));
  StatusText st;
  set(st.text, "slung peer test");
  out(encode(st, seq++, 1, 1, buf));
  NamedValueFloat nv;
  nv.time_boot_ms = 5000;
  nv.value = 0.1875f;
  set(nv.name, "theta_L");
  out(encode(nv, seq++, 1, 1, buf));
  DebugVect d;
  d.time_usec = 123456789;
  d.x = 0.25f;
  d.y = -0.125f;
  set(d.name, "LOAD_ANG");
  out(encode(d, seq++, 1, 1, buf));
  close(fd);
  return 0;
}

void print(const Frame& fr) {
  const std::uint8_t* p = fr.payload.data();
  std::string j = "{\"msgid\":" + std::to_string(fr.msgid);
  switch (fr.msgid) {
    case Heartbeat::kId: {
      Heartbeat m;
      unpack(p, m);
      j += ",\"custom_mode\":" + std::to_string(m.custom_mode) +
           ",\"type\":" + std::to_string(m.type) + ",\"autopilot\":" + std::to_string(m.autopilot) +
           ",\"base_mode\":" + std::to_string(m.base_mode) +
           ",\"system_status\":" + std::to_string(m.system_status) +
           ",\"mavlink_version\":" + std::to_string(m.mavlink_version);
      break;
    }
    case Attitude::kId: {
      Attitude m;
      unpack(p, m);
      j += ",\"time_boot_ms\":" + std::to_string(m.time_boot_ms) + ",\"roll\":" + f(m.roll) +
           ",\"pitch\":" + f(m.pitch) + ",\"yaw\":" + f(m.yaw) +
           ",\"rollspeed\":" + f(m.rollspeed) + ",\"pitchspeed\":" + f(m.pitchspeed) +
           ",\"yawspeed\":" + f(m.yawspeed);
      break;
    }
    case LocalPositionNed::kId: {
      LocalPositionNed m;
      unpack(p, m);
      j += ",\"time_boot_ms\":" + std::to_string(m.time_boot_ms) + ",\"x\":" + f(m.x) +
           ",\"y\":" + f(m.y) + ",\"z\":" + f(m.z) + ",\"vx\":" + f(m.vx) + ",\"vy\":" + f(m.vy) +
           ",\"vz\":" + f(m.vz);
      break;
    }
    case SetAttitudeTarget::kId: {
      SetAttitudeTarget m;
      unpack(p, m);
      j += ",\"time_boot_ms\":" + std::to_string(m.time_boot_ms) + ",\"q\":" + arr(m.q) +
           ",\"thrust\":" + f(m.thrust) + ",\"target_system\":" + std::to_string(m.target_system) +
           ",\"target_component\":" + std::to_string(m.target_component) +
           ",\"type_mask\":" + std::to_string(m.type_mask);
      break;
    }
    case AttitudeTarget::kId: {
      AttitudeTarget m;
      unpack(p, m);
      j += ",\"time_boot_ms\":" + std::to_string(m.time_boot_ms) + ",\"q\":" + arr(m.q) +
           ",\"body_roll_rate\":" + f(m.body_roll_rate) +
           ",\"body_pitch_rate\":" + f(m.body_pitch_rate) +
           ",\"body_yaw_rate\":" + f(m.body_yaw_rate) + ",\"thrust\":" + f(m.thrust) +
           ",\"type_mask\":" + std::to_string(m.type_mask);
      break;
    }
    case CommandLong::kId: {
      CommandLong m;
      unpack(p, m);
      j += ",\"param\":" + arr(m.param) + ",\"command\":" + std::to_string(m.command) +
           ",\"target_system\":" + std::to_string(m.target_system) +
           ",\"target_component\":" + std::to_string(m.target_component);
      break;
    }
    case CommandAck::kId: {
      CommandAck m;
      unpack(p, m);
      j += ",\"command\":" + std::to_string(m.command) + ",\"result\":" + std::to_string(m.result) +
           ",\"progress\":" + std::to_string(m.progress) +
           ",\"result_param2\":" + std::to_string(m.result_param2) +
           ",\"target_system\":" + std::to_string(m.target_system) +
           ",\"target_component\":" + std::to_string(m.target_component);
      break;
    }
    case StatusText::kId: {
      StatusText m;
      unpack(p, m);
      j += ",\"severity\":" + std::to_string(m.severity) + ",\"text\":\"" + str(m.text) + "\"";
      break;
    }
    case NamedValueFloat::kId: {
      NamedValueFloat m;
      unpack(p, m);
      j += ",\"time_boot_ms\":" + std::to_string(m.time_boot_ms) + ",\"value\":" + f(m.value) +
           ",\"name\":\"" + str(m.name) + "\"";
      break;
    }
    case DebugVect::kId: {
      DebugVect m;
      unpack(p, m);
      j += ",\"time_usec\":" + std::to_string(m.time_usec) + ",\"x\":" + f(m.x) +
           ",\"y\":" + f(m.y) + ",\"z\":" + f(m.z) + ",\"name\":\"" + str(m.name) + "\"";
      break;
    }
    default:
      break;
  }
  std::printf("%s}\n", j.c_str());
  std::fflush(stdout);
}

int recv_all(int port, int count) {
  const int fd = socket(AF_INET, SOCK_DGRAM, 0);
  const sockaddr_in me = loopback(port);
  if (bind(fd, reinterpret_cast<const sockaddr*>(&me), sizeof me) != 0) {
    std::perror("bind");
    return 1;
  }
  timeval tv{20, 0};
  setsockopt(fd, SOL_SOCKET, SO_RCVTIMEO, &tv, sizeof tv);
  std::printf("{\"ready\":true}\n");
  std::fflush(stdout);
  Parser parser;
  std::uint8_t buf[2048];
  int got = 0;
  while (got < count) {
    const ssize_t n = recv(fd, buf, sizeof buf, 0);
    if (n <= 0) {
      std::fprintf(stderr, "timeout after %d messages\n", got);
      return 1;
    }
    for (ssize_t i = 0; i < n; ++i)
      if (parser.push(buf[i])) {
        print(parser.frame());
        ++got;
        while (parser.poll()) {
          print(parser.frame());
          ++got;
        }
      }
  }
  close(fd);
  return 0;
}

}  // namespace

int main(int argc, char** argv) {
  if (argc >= 3 && std::string(argv[1]) == "send") return send_all(std::atoi(argv[2]));
  if (argc >= 4 && std::string(argv[1]) == "recv")
    return recv_all(std::atoi(argv[2]), std::atoi(argv[3]));
  std::fprintf(stderr, "usage: mavlink_peer send PORT | recv PORT COUNT\n");
  return 2;
}
