#include "slung/flight/safety.hpp"

#include <algorithm>
#include <cmath>
#include <numbers>

namespace slung::flight {

const char* to_string(StopReason r) {
  switch (r) {
    case StopReason::kNone:
      return "none";
    case StopReason::kCompleted:
      return "completed";
    case StopReason::kInterrupted:
      return "interrupted";
    case StopReason::kStateTimeout:
      return "link lost (no state)";
    case StopReason::kLoadTimeout:
      return "link lost (no load angles)";
    case StopReason::kSwingLimit:
      return "swing limit";
    case StopReason::kDiverged:
      return "diverged";
    case StopReason::kBadState:
      return "bad data (state samples rejected)";
    case StopReason::kBadLoad:
      return "bad data (load-angle samples rejected)";
    case StopReason::kHeartbeatLost:
      return "heartbeat lost";
    case StopReason::kModeChange:
      return "mode change (the vehicle left the commanded mode)";
    case StopReason::kRefusedNoHeartbeat:
      return "refused: no heartbeat";
    case StopReason::kRefusedMode:
      return "refused: the vehicle is not in the commanded mode";
    case StopReason::kRefusedNoData:
      return "refused: no position, attitude and load-angle data";
    case StopReason::kRefusedFarFromStart:
      return "refused: the vehicle is not at simulation.initial.position";
    case StopReason::kImuTimeout:
      return "link lost (no IMU)";
    case StopReason::kBadImu:
      return "bad data (IMU samples rejected)";
    case StopReason::kRefusedNoImu:
      return "refused: no position, attitude and IMU data";
    case StopReason::kRefusedParams:
      return "refused: the vehicle's parameters";
    case StopReason::kRefusedTakeoff:
      return "refused: the take-off did not complete";
    case StopReason::kRefusedStaleData:
      return "refused: data not arriving at flight.start_min_rate (stale)";
    case StopReason::kLoopOverrun:
      return "loop overrun (the control loop fell behind its schedule)";
    case StopReason::kRefusedNotArmed:
      return "refused: the vehicle is not armed (or its custom mode is not in force)";
    case StopReason::kDisarmed:
      return "disarmed (the vehicle reported itself disarmed)";
  }
  return "unknown";
}

int exit_code(StopReason r) {
  switch (r) {
    case StopReason::kNone:
    case StopReason::kCompleted:
      return 0;
    case StopReason::kRefusedNoHeartbeat:
    case StopReason::kRefusedMode:
    case StopReason::kRefusedNoData:
    case StopReason::kRefusedFarFromStart:
    case StopReason::kRefusedNoImu:
    case StopReason::kRefusedParams:
    case StopReason::kRefusedTakeoff:
    case StopReason::kRefusedStaleData:
    case StopReason::kRefusedNotArmed:
      return 3;
    default:
      return 4;
  }
}

StopReason check_flight(double t, const LinkTimes& times, double swing_deg, bool interrupted,
                        const SafetyLimits& limits) {
  if (interrupted) return StopReason::kInterrupted;
  // written so that a NaN time or swing stops too
  if (!(t - times.state <= limits.link_timeout) || !(t - times.attitude <= limits.link_timeout))
    return times.state_rejected ? StopReason::kBadState : StopReason::kStateTimeout;
  if (limits.need_load_angles && !(t - times.load <= limits.link_timeout))
    return times.load_rejected ? StopReason::kBadLoad : StopReason::kLoadTimeout;
  if (limits.need_imu && !(t - times.imu <= limits.link_timeout))
    return times.imu_rejected ? StopReason::kBadImu : StopReason::kImuTimeout;
  if (!(swing_deg <= limits.swing_limit_deg)) return StopReason::kSwingLimit;
  return StopReason::kNone;
}

StopReason check_vehicle(double t, double last_heartbeat, bool commandable_mode,
                         const SafetyLimits& limits) {
  if (!(t - last_heartbeat <= limits.heartbeat_timeout)) return StopReason::kHeartbeatLost;
  if (!commandable_mode) return StopReason::kModeChange;
  return StopReason::kNone;
}

StopReason check_step(double t, const LinkTimes& times, double swing_deg, bool interrupted,
                      double last_heartbeat, bool commandable_mode, bool armed_in_mode,
                      const SafetyLimits& limits) {
  StopReason r = check_flight(t, times, swing_deg, interrupted, limits);
  if (r == StopReason::kNone) r = check_vehicle(t, last_heartbeat, commandable_mode, limits);
  if (r == StopReason::kNone && !armed_in_mode) r = StopReason::kDisarmed;
  return r;
}

StopReason check_setpoint_swing(double estimate_deg, bool encoders_fresh, double encoders_deg,
                                const SafetyLimits& limits) {
  const double swing = encoders_fresh ? std::max(estimate_deg, encoders_deg) : estimate_deg;
  return swing <= limits.swing_limit_deg ? StopReason::kNone : StopReason::kSwingLimit;
}

bool hands_over(StopReason r) {
  switch (r) {
    case StopReason::kCompleted:
    case StopReason::kSwingLimit:
    case StopReason::kDiverged:
    case StopReason::kInterrupted:
    case StopReason::kLoadTimeout:
    case StopReason::kBadLoad:
    case StopReason::kImuTimeout:
    case StopReason::kBadImu:
    case StopReason::kLoopOverrun:
      return true;
    default:
      return false;
  }
}

HandOver hand_over(const HandOverState& s, const SafetyLimits& limits) {
  if (!s.hold_on_stop) return HandOver::kNoHoldAsked;
  if (!hands_over(s.stop)) return HandOver::kNotOurs;
  const bool in_mode =
      s.flying_in_mode && (!s.needs_heartbeat_after_stop || s.heartbeat_after_stop);
  if (!in_mode) return HandOver::kLeftMode;
  // written so that a NaN age is not fresh
  const bool fresh = !s.state_rejected && s.state_age <= std::min(limits.link_timeout, kHoldAge);
  if (!fresh || s.link_closed) return HandOver::kNoFreshState;
  return HandOver::kHold;
}

bool hand_over_waits(const HandOverState& s) {
  return s.needs_heartbeat_after_stop && s.hold_on_stop && hands_over(s.stop);
}

bool plausible_state(const Vec3& p, const Vec3& v, const Vec3* last_p, double dt,
                     const PlausibleLimits& lim) {
  if (!p.allFinite() || !v.allFinite()) return false;
  if (!(p.norm() <= lim.position_m) || !(v.norm() <= lim.speed_mps)) return false;
  if (last_p != nullptr &&
      !((p - *last_p).norm() <= lim.speed_mps * std::max(0.0, dt) + lim.jump_margin_m))
    return false;
  return true;
}

bool plausible_attitude(double roll, double pitch, double yaw) {
  constexpr double pi = std::numbers::pi;
  return std::abs(roll) <= pi && std::abs(pitch) <= pi && std::abs(yaw) <= 2.0 * pi;
}

bool plausible_load(double phi, double theta, const PlausibleLimits& lim) {
  return std::abs(phi) < lim.load_angle_rad && std::abs(theta) < lim.load_angle_rad;
}

namespace {

// one stream's freshness: never arrived, stale (latest too old or too few in the last
// second), or fresh; written so that a NaN time is stale
enum class Freshness { kNever, kStale, kFresh };
Freshness freshness(double t, double last, std::size_t count, const SafetyLimits& limits) {
  if (last < -1.0) return Freshness::kNever;
  if (!(t - last <= limits.link_timeout) || !(static_cast<double>(count) >= limits.start_min_rate))
    return Freshness::kStale;
  return Freshness::kFresh;
}

StopReason check_streams(double t, const LinkTimes& times, const StreamCounts& c,
                         std::size_t load_count, const SafetyLimits& needs, const char** stream) {
  struct Need {
    bool needed;
    double last;
    std::size_t count;
    const char* name;
    StopReason never;
  };
  const Need streams[] = {
      {true, times.state, c.state, "state", StopReason::kRefusedNoData},
      {true, times.attitude, c.attitude, "attitude", StopReason::kRefusedNoData},
      {needs.need_load_angles, times.load, load_count, "load angles", StopReason::kRefusedNoData},
      {needs.need_imu, times.imu, c.imu, "IMU", StopReason::kRefusedNoImu},
  };
  for (const Need& n : streams) {
    if (!n.needed) continue;
    const Freshness f = freshness(t, n.last, n.count, needs);
    if (f == Freshness::kFresh) continue;
    if (stream != nullptr) *stream = n.name;
    return f == Freshness::kNever ? n.never : StopReason::kRefusedStaleData;
  }
  return StopReason::kNone;
}

}  // namespace

StopReason check_start(double t, bool have_heartbeat, bool commandable_mode, const LinkTimes& times,
                       const StreamCounts& last_second, const SafetyLimits& needs,
                       const char** stream) {
  if (!have_heartbeat) return StopReason::kRefusedNoHeartbeat;
  if (!commandable_mode) return StopReason::kRefusedMode;
  return check_streams(t, times, last_second, last_second.load, needs, stream);
}

StopReason check_before_arming(double t, bool have_heartbeat, const LinkTimes& times,
                               const StreamCounts& last_second, const SafetyLimits& needs,
                               const char** stream) {
  if (!have_heartbeat) return StopReason::kRefusedNoHeartbeat;
  // the load angles' latest arrival, accepted or not, is what counts here
  LinkTimes arrived = times;
  arrived.load = times.load_arrived;
  return check_streams(t, arrived, last_second, last_second.load_arrived, needs, stream);
}

SampleClock::Verdict SampleClock::take(double arrival, double stamp, double& lag) {
  const double offset = arrival - stamp;
  if (!std::isfinite(offset)) return Verdict::kBackwards;
  if (started_ && stamp == last_stamp_) return Verdict::kRepeat;
  if (started_ && stamp < last_stamp_) return Verdict::kBackwards;
  // the least offset forgets at kDriftRate, so that two clocks running up to 1000 ppm apart
  // never add up to a lag; a backlog grows the offset at up to 1 s a second, and is seen
  if (started_) min_offset_ += kDriftRate * std::max(0.0, arrival - last_arrival_);
  if (!started_ || offset < min_offset_) min_offset_ = offset;
  started_ = true;
  last_stamp_ = stamp;
  last_arrival_ = arrival;
  lag = offset - min_offset_;
  return Verdict::kNew;
}

void RecentArrivals::add(double t) {
  t_[head_] = t;
  head_ = (head_ + 1) % kCapacity;
  if (n_ < kCapacity) ++n_;
}

std::size_t RecentArrivals::count(double t, double window) const {
  std::size_t c = 0;
  for (std::size_t k = 0; k < n_; ++k) {
    const double a = t_[(head_ + kCapacity - 1 - k) % kCapacity];  // newest first
    if (!(a > t - window)) break;
    if (a <= t) ++c;
  }
  return c;
}

void RecentArrivals::shift(double dt) {
  for (std::size_t k = 0; k < n_; ++k) t_[(head_ + kCapacity - 1 - k) % kCapacity] -= dt;
}

bool plausible_imu(const Vec3& f, const Vec3& w, const PlausibleLimits& lim) {
  return f.allFinite() && w.allFinite() && f.norm() <= lim.specific_force_mps2 &&
         w.norm() <= lim.rate_radps;
}

}  // namespace slung::flight
