#include "slung/flight/safety.hpp"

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
    case StopReason::kRefusedNoHeartbeat:
      return "refused: no heartbeat";
    case StopReason::kRefusedMode:
      return "refused: the vehicle is not in the commanded mode";
    case StopReason::kRefusedNoData:
      return "refused: no position, attitude and load-angle data";
    case StopReason::kRefusedFarFromStart:
      return "refused: the vehicle is not at simulation.initial.position";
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
    return StopReason::kStateTimeout;
  if (!(t - times.load <= limits.link_timeout)) return StopReason::kLoadTimeout;
  if (!(swing_deg <= limits.swing_limit_deg)) return StopReason::kSwingLimit;
  return StopReason::kNone;
}

StopReason check_start(bool have_heartbeat, bool commandable_mode, const LinkTimes& times) {
  if (!have_heartbeat) return StopReason::kRefusedNoHeartbeat;
  if (!commandable_mode) return StopReason::kRefusedMode;
  if (times.state < -1.0 || times.attitude < -1.0 || times.load < -1.0)
    return StopReason::kRefusedNoData;
  return StopReason::kNone;
}

}  // namespace slung::flight
