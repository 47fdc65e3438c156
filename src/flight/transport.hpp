#pragma once
// One MAVLink link's transport: UDP (a datagram socket that sends to its peer, or listens
// and learns the peer from the first datagram) or TCP (a stream to the autopilot, as SITL's
// serial ports). Non-blocking sends and receives; the addresses are parsed in bridge.hpp.

#include <netinet/in.h>
#include <sys/types.h>

#include <array>
#include <chrono>
#include <cstddef>
#include <cstdint>
#include <string>
#include <vector>

#include "slung/io/mavlink.hpp"
#include "slung/io/tlog.hpp"

namespace slung::flight {

using Clock = std::chrono::steady_clock;

/// The flight's telemetry log (io/tlog.hpp): every frame sent and every frame received that
/// the parser took (known, its checksum good), stamped with the wall clock, into memory
/// reserved before the flight; when that is full the frames after are left out and counted
/// (no allocation while flying).
struct TelemetryRecorder {
  io::TlogRecorder tlog;
  void add(const std::uint8_t* p, std::size_t n);
};

struct Socket {
  int fd = -1;
  bool tcp = false;
  bool closed = false;  ///< TCP: the autopilot closed the connection
  sockaddr_in peer{};
  bool has_peer = false;
  std::size_t dropped = 0;  ///< TCP: frames dropped because the socket would not take them
  std::size_t ignored = 0;  ///< datagrams from another address than the peer
  TelemetryRecorder* recorder = nullptr;  ///< records each frame sent, where set
  static constexpr int kForeignPerCall = 64;

  Socket() = default;
  Socket(const Socket&) = delete;
  Socket& operator=(const Socket&) = delete;
  ~Socket();
  /// UDP to host:port, or (bind_to) listening there
  bool open(const std::string& host, int port, bool bind_to);
  /// a TCP connection to host:port, retried until `until` (SITL opens its port a moment
  /// after it starts); each try waits at most 1 s for the handshake, so that a signal or the
  /// deadline is never held up by a host that does not answer. false: nobody accepted it
  bool connect_tcp(const std::string& host, int port, Clock::time_point until);
  /// TCP: the tail of a frame the socket did not take goes first next time; a frame that
  /// does not fit behind what is still pending is dropped and counted, never blocking
  void send(const std::uint8_t* p, std::size_t n);
  /// TCP: send what is pending
  void flush();
  /// non-blocking receive. UDP: learns the peer from the first datagram, and from then on
  /// takes datagrams from that peer only (others are dropped and counted): one client, one
  /// vehicle. TCP: the stream's bytes; a closed stream reads as silence
  ssize_t recv(std::uint8_t* p, std::size_t n);

 private:
  std::array<std::uint8_t, 8192> pending_{};
  std::size_t pending_n_ = 0;
};

/// Encode one message with the next sequence number and send it.
template <typename M>
void send_msg(Socket& u, const M& m, std::uint8_t& seq, std::uint8_t sysid, std::uint8_t compid) {
  std::uint8_t buf[mavlink::kMaxFrame];
  u.send(buf, mavlink::encode(m, seq++, sysid, compid, buf));
}

}  // namespace slung::flight
