#include "transport.hpp"

#include <arpa/inet.h>
#include <netinet/tcp.h>
#include <poll.h>
#include <sys/socket.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <cstring>
#include <thread>

#include "signals.hpp"
#include "slung/flight/bridge.hpp"
#include "slung/io/scenario_yaml.hpp"
#include "slung/io/tlog.hpp"

namespace slung::flight {

Socket::~Socket() {
  if (fd >= 0) close(fd);
}

bool Socket::open(const std::string& host, int port, bool bind_to) {
  fd = socket(AF_INET, SOCK_DGRAM, 0);
  if (fd < 0) return false;
  sockaddr_in a{};
  a.sin_family = AF_INET;
  a.sin_port = htons(static_cast<std::uint16_t>(port));
  if (inet_pton(AF_INET, host.c_str(), &a.sin_addr) != 1) return false;
  timeval tv{0, 1000};
  setsockopt(fd, SOL_SOCKET, SO_RCVTIMEO, &tv, sizeof tv);
  if (bind_to) return ::bind(fd, reinterpret_cast<sockaddr*>(&a), sizeof a) == 0;
  peer = a;
  has_peer = true;
  return true;
}

bool Socket::connect_tcp(const std::string& host, int port, Clock::time_point until) {
  sockaddr_in a{};
  a.sin_family = AF_INET;
  a.sin_port = htons(static_cast<std::uint16_t>(port));
  if (inet_pton(AF_INET, host.c_str(), &a.sin_addr) != 1) return false;
  tcp = true;
  for (;;) {
    fd = socket(AF_INET, SOCK_STREAM | SOCK_NONBLOCK, 0);
    if (fd < 0) return false;
    bool up = ::connect(fd, reinterpret_cast<sockaddr*>(&a), sizeof a) == 0;
    if (!up && errno == EINPROGRESS) {
      pollfd pf{fd, POLLOUT, 0};
      int err = 0;
      socklen_t len = sizeof err;
      up = poll(&pf, 1, 1000) == 1 && getsockopt(fd, SOL_SOCKET, SO_ERROR, &err, &len) == 0 &&
           err == 0;
    }
    if (up) break;
    close(fd);
    fd = -1;
    if (Clock::now() > until || g_stop) return false;
    std::this_thread::sleep_for(std::chrono::milliseconds(200));
  }
  const int one = 1;
  setsockopt(fd, IPPROTO_TCP, TCP_NODELAY, &one, sizeof one);
  peer = a;
  has_peer = true;
  return true;
}

void TelemetryRecorder::add(const std::uint8_t* p, std::size_t n) {
  const auto now = std::chrono::system_clock::now().time_since_epoch();
  tlog.add(static_cast<std::uint64_t>(
               std::chrono::duration_cast<std::chrono::microseconds>(now).count()),
           {p, n});
}

void Socket::send(const std::uint8_t* p, std::size_t n) {
  if (!has_peer || closed) return;
  if (recorder) recorder->add(p, n);
  if (!tcp) {
    sendto(fd, p, n, 0, reinterpret_cast<const sockaddr*>(&peer), sizeof peer);
    return;
  }
  // a stream: a cut frame would cost the autopilot's parser that frame and the next
  flush();
  if (closed) return;
  if (pending_n_ == 0) {
    const ssize_t sent = ::send(fd, p, n, MSG_NOSIGNAL | MSG_DONTWAIT);
    if (sent < 0 && errno != EAGAIN && errno != EWOULDBLOCK) {
      closed = true;
      return;
    }
    const std::size_t done = sent > 0 ? static_cast<std::size_t>(sent) : 0;
    if (done == n) return;
    p += done;
    n -= done;
  }
  if (pending_n_ + n > pending_.size()) {
    ++dropped;
    return;
  }
  std::memcpy(pending_.data() + pending_n_, p, n);
  pending_n_ += n;
}

void Socket::flush() {
  if (pending_n_ == 0) return;
  const ssize_t sent = ::send(fd, pending_.data(), pending_n_, MSG_NOSIGNAL | MSG_DONTWAIT);
  if (sent < 0) {
    if (errno != EAGAIN && errno != EWOULDBLOCK) closed = true;
    return;
  }
  const auto done = static_cast<std::size_t>(sent);
  std::memmove(pending_.data(), pending_.data() + done, pending_n_ - done);
  pending_n_ -= done;
}

ssize_t Socket::recv(std::uint8_t* p, std::size_t n) {
  if (tcp) {
    if (closed) return 0;
    const ssize_t got = ::recv(fd, p, n, MSG_DONTWAIT);
    if (got == 0) closed = true;
    return got;
  }
  // at most kForeignPerCall datagrams from others per call, so that a flood from another
  // address cannot hold the caller here
  for (int k = 0; k < kForeignPerCall; ++k) {
    sockaddr_in from{};
    socklen_t len = sizeof from;
    const ssize_t got = recvfrom(fd, p, n, MSG_DONTWAIT, reinterpret_cast<sockaddr*>(&from), &len);
    if (got <= 0) return got;
    if (!has_peer) {
      peer = from;
      has_peer = true;
    }
    if (from.sin_addr.s_addr == peer.sin_addr.s_addr && from.sin_port == peer.sin_port) return got;
    ++ignored;
  }
  errno = EAGAIN;
  return -1;
}

bool is_loopback(const std::string& host) {
  in_addr a{};
  return inet_pton(AF_INET, host.c_str(), &a) == 1 && (ntohl(a.s_addr) >> 24) == 127;
}

void parse_address(const std::string& text, bool allow_remote, std::string& host, int& port,
                   bool& tcp) {
  tcp = text.compare(0, 4, "tcp:") == 0;
  const auto colon = text.rfind(':');
  if ((!tcp && text.compare(0, 4, "udp:") != 0) || colon == std::string::npos || colon < 4)
    throw io::ScenarioError(text +
                            ": expected udp:HOST:PORT or tcp:HOST:PORT, e.g. udp:127.0.0.1:14550");
  host = text.substr(4, colon - 4);
  // the port: 1 to 5 digits and nothing else (no sign, no space, no trailing text)
  const std::string digits = text.substr(colon + 1);
  port = -1;
  if (!digits.empty() && digits.size() <= 5 &&
      std::all_of(digits.begin(), digits.end(), [](char c) { return c >= '0' && c <= '9'; }))
    port = std::stoi(digits);
  if (port <= 0 || port > 65535) throw io::ScenarioError(text + ": the port must be in [1, 65535]");
  in_addr a{};
  if (inet_pton(AF_INET, host.c_str(), &a) != 1)
    throw io::ScenarioError(text + ": '" + host + "' is not an IPv4 address");
  if (!allow_remote && !is_loopback(host))
    throw io::ScenarioError(
        text + ": not a loopback address (127.x.x.x); pass --allow-remote to leave this machine");
}

void parse_udp_address(const std::string& text, bool allow_remote, std::string& host, int& port) {
  bool tcp = false;
  if (text.compare(0, 4, "tcp:") == 0)
    throw io::ScenarioError(text + ": expected udp:HOST:PORT (this end serves UDP only)");
  parse_address(text, allow_remote, host, port, tcp);
}

}  // namespace slung::flight
