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

StopReason check_start(bool have_heartbeat, bool commandable_mode, const LinkTimes& times,
                       const SafetyLimits& needs) {
  if (!have_heartbeat) return StopReason::kRefusedNoHeartbeat;
  if (!commandable_mode) return StopReason::kRefusedMode;
  if (times.state < -1.0 || times.attitude < -1.0 || (needs.need_load_angles && times.load < -1.0))
    return StopReason::kRefusedNoData;
  if (needs.need_imu && times.imu < -1.0) return StopReason::kRefusedNoImu;
  return StopReason::kNone;
}

bool plausible_imu(const Vec3& f, const Vec3& w, const PlausibleLimits& lim) {
  return f.allFinite() && w.allFinite() && f.norm() <= lim.specific_force_mps2 &&
         w.norm() <= lim.rate_radps;
}

}  // namespace slung::flight
