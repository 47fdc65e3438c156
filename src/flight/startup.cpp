#include "slung/flight/startup.hpp"

#include <cmath>
#include <cstring>

#include "slung/io/mavlink.hpp"

namespace slung::flight {
namespace {

constexpr WantedParam kWantedParams[] = {
    {"MOT_THST_HOVER", true, false},   {"GUID_OPTIONS", true, false},
    {"ATC_ANGLE_BOOST", false, false}, {"ANGLE_BOOST", false, false},
    {"GUID_TIMEOUT", false, false},    {"SIM_SPEEDUP", true, true}};

constexpr std::uint32_t kGuidOptionThrust = 8;  // GUID_OPTIONS bit 3: thrust, not climb rate
// MAVLink commands of the take-off
constexpr std::uint16_t kDoSetMode = 176, kArmDisarm = 400, kTakeoff = 22, kMessageInterval = 511;

}  // namespace

bool ParamValues::get(const char* name, double& value) const {
  for (std::size_t i = 0; i < n_; ++i)
    if (std::strncmp(entries_[i].first.data(), name, 16) == 0) {
      value = entries_[i].second;
      return true;
    }
  return false;
}

void ParamValues::set(const std::array<char, 16>& id, double value) {
  std::size_t i = 0;
  while (i < n_ && std::strncmp(entries_[i].first.data(), id.data(), 16) != 0) ++i;
  if (i == n_ && n_ < entries_.size()) ++n_;
  if (i < n_) entries_[i] = {id, value};
}

void ParamValues::forget(const char* name) {
  for (std::size_t i = 0; i < n_; ++i)
    if (std::strncmp(entries_[i].first.data(), name, 16) == 0) {
      entries_[i] = entries_[--n_];
      return;
    }
}

int CommandAcks::get(std::uint16_t command) const {
  for (std::size_t i = 0; i < n_; ++i)
    if (entries_[i].first == command) return entries_[i].second;
  return -1;
}

void CommandAcks::set(std::uint16_t command, int result) {
  std::size_t i = 0;
  while (i < n_ && entries_[i].first != command) ++i;
  if (i == n_ && n_ < entries_.size()) ++n_;
  if (i < n_) entries_[i] = {command, result};
}

void CommandAcks::forget(std::uint16_t command) {
  for (std::size_t i = 0; i < n_; ++i)
    if (entries_[i].first == command) {
      entries_[i] = entries_[--n_];
      return;
    }
}

std::span<const WantedParam> wanted_params() { return kWantedParams; }

bool wanted_param(const char* id) {
  for (const WantedParam& w : kWantedParams)
    if (std::strncmp(id, w.name, 16) == 0) return true;
  return false;
}

std::string check_hover(const HoverLimits& limits, double expected, double hover,
                        const std::string& what) {
  const safety::Bound& range = limits.range;
  const std::string value = what + " = " + std::to_string(hover);
  if (!range.contains(hover))
    return value + " is outside [" + std::to_string(range.lo) + ", " + std::to_string(range.hi) +
           "]: " + range.why;
  if (!(hover > limits.thrust_min && hover < limits.thrust_max))
    return value + " is outside (" + std::to_string(limits.thrust_min) + ", " +
           std::to_string(limits.thrust_max) + "), controller.attitude.thrust_min/max";
  const double k = safety::kHoverThrottleFactor;
  if (!(hover >= expected / k && hover <= expected * k))
    return value + " is more than a factor " + std::to_string(k).substr(0, 3) +
           " from controller.attitude.hover_thrust = " + std::to_string(expected) +
           ", the throttle at which the scenario's " +
           std::to_string(limits.total_mass_kg).substr(0, 6) +
           " kg hover: the vehicle carries another mass or has other motors than the scenario "
           "says (set controller.attitude.hover_thrust to the vehicle's)";
  return "";
}

std::string check_params(const HoverLimits& limits, double expected, double hover, double options,
                         double boost) {
  const auto bits = std::isfinite(options) && options >= 0.0 && options < 4294967296.0
                        ? static_cast<std::uint32_t>(options)
                        : 0u;
  if ((bits & kGuidOptionThrust) == 0)
    return "GUID_OPTIONS = " + std::to_string(bits) +
           " lacks bit 3 (8): ArduCopter would read slung's thrust as a climb rate";
  if (!(boost == 0.0))
    return "ATC_ANGLE_BOOST (ANGLE_BOOST) = " + std::to_string(boost) +
           ": ArduCopter would raise the thrust with the tilt again on top of slung's mapping "
           "(set it to 0)";
  return check_hover(limits, expected, hover, "MOT_THST_HOVER");
}

Startup::Startup(StartupConfig config, double hover_thrust)
    : c_(std::move(config)),
      hover_thrust_(hover_thrust),
      params_done_(!c_.read_params && !(c_.sitl_takeoff > 0.0)),
      phase_(c_.sitl_takeoff > 0.0 ? Takeoff::kMode : Takeoff::kDone),
      takeoff_done_at_(c_.sitl_takeoff > 0.0 ? -1.0 : 0.0) {}

bool Startup::asked(const WantedParam& w) const {
  return w.for_takeoff ? c_.sitl_takeoff > 0.0 : c_.read_params;
}

std::string Startup::missing_params(const VehicleView& v) const {
  std::string text;
  double value = 0.0;
  for (const auto& w : kWantedParams)
    if (asked(w) && w.required && !v.params.get(w.name, value))
      text += (text.empty() ? "" : ", ") + std::string(w.name);
  if (c_.sitl_takeoff > 0.0 && !v.params.get("SIM_SPEEDUP", value))
    text += " (SIM_SPEEDUP: only a SITL has it; --sitl-takeoff takes off no real vehicle)";
  return text;
}

bool Startup::refuse(StartupStep& out, StopReason why, std::string text) const {
  out.outcome = StartupStep::Outcome::kRefuse;
  out.refusal = why;
  out.text = std::move(text);
  return true;
}

void Startup::command(StartupStep& out, std::uint16_t id, std::array<float, 7> args) const {
  out.actions.push_back({StartupAction::Kind::kCommand, nullptr, id, args});
}

StartupStep Startup::step(int tick, double t, VehicleView v, bool interrupted) {
  StartupStep out;
  if (!params_done_ && v.have_heartbeat && read_params(tick, t, v, out)) return out;
  // the take-off, once the vehicle's parameters allow the flight
  if (phase_ != Takeoff::kDone && params_done_ && v.have_heartbeat && v.times.state > -1e8 &&
      take_off(t, v, out))
    return out;
  // level hover set-points only while the vehicle's state is fresh: a vehicle in the mode
  // that slung cannot see is given nothing to follow, and its own offboard loss takes over
  const double lt = c_.limits.link_timeout;
  const bool state_fresh =
      t - v.times.state <= lt && t - v.times.attitude <= lt && !v.times.state_rejected;
  if (c_.dialect->hover_setpoints_before_start() && tick % 4 == 0 && v.have_heartbeat &&
      state_fresh)
    out.actions.push_back({StartupAction::Kind::kHoverSetpoint});
  check(t, v, interrupted, out);
  return out;
}

// --read-params, --sitl-takeoff: asked every 100 ticks until answered; the optional ones are
// waited for 1 s (of the vehicle's time) after the required ones came. true: refused
bool Startup::read_params(int tick, double t, const VehicleView& v, StartupStep& out) {
  bool required = true, all = true;
  double value = 0.0;
  for (const auto& w : kWantedParams) {
    if (!asked(w)) continue;
    const bool got = v.params.get(w.name, value);
    if (!got && tick % 100 == 0)
      out.actions.push_back({StartupAction::Kind::kRequestParam, w.name});
    all = all && got;
    if (w.required) required = required && got;
  }
  if (required && params_answered_at_ < 0.0) params_answered_at_ = t;
  if (!(required && (all || t - params_answered_at_ > 1.0))) return false;
  params_done_ = true;
  for (const auto& w : kWantedParams)
    if (asked(w) && v.params.get(w.name, value)) reported_.emplace_back(w.name, value);
  // a SITL's speed-up is a finite, positive factor: anything else is no proof of one
  double speedup_param = 0.0;
  if (c_.sitl_takeoff > 0.0 && v.params.get("SIM_SPEEDUP", speedup_param) &&
      !(speedup_param > 0.0 && speedup_param <= 1000.0))
    return refuse(out, StopReason::kRefusedParams,
                  "refused: SIM_SPEEDUP = " + std::to_string(speedup_param) +
                      " is no SITL's speed-up (--sitl-takeoff takes off no real vehicle)");
  if (!c_.read_params) return false;
  double hover = 0.0, options = 0.0, boost = 0.0;
  v.params.get("MOT_THST_HOVER", hover);
  v.params.get("GUID_OPTIONS", options);
  const bool have_boost =
      v.params.get("ATC_ANGLE_BOOST", boost) || v.params.get("ANGLE_BOOST", boost);
  if (!have_boost)
    return refuse(out, StopReason::kRefusedParams,
                  "refused: the vehicle did not report ATC_ANGLE_BOOST (ANGLE_BOOST "
                  "before 4.7), which must be 0");
  const std::string problem = check_params(c_.hover, hover_thrust_, hover, options, boost);
  if (!problem.empty()) return refuse(out, StopReason::kRefusedParams, "refused: " + problem);
  hover_thrust_ = hover;
  params_hover_flown_ = hover;
  return false;
}

// --sitl-takeoff: mode, arm, take off, hold for 2 s within 0.3 m of the height, then settle
// (settle()). Its windows are the vehicle's time. true: refused
bool Startup::take_off(double t, VehicleView& v, StartupStep& out) {
  const bool guided = c_.dialect->commandable(v.mode);
  const bool ask = t - last_ask_ >= 1.0;
  const auto mode = static_cast<float>(c_.dialect->guided_mode());
  if (phase_ == Takeoff::kMode && v.armed) {
    // armed already (not by slung): airborne or not, slung takes no part in its take-off
    takeoff_.skipped = true;
    phase_ = Takeoff::kDone;
  } else if (phase_ == Takeoff::kMode && guided) {
    phase_ = Takeoff::kArm;
  } else if (phase_ == Takeoff::kMode && ask) {
    command(out, kDoSetMode, {1.0f, mode, 0, 0, 0, 0, 0});
    last_ask_ = t;
  } else if (phase_ == Takeoff::kArm && v.armed) {
    ground_z_ = v.p_N.z();
    phase_ = Takeoff::kClimb;
    last_ask_ = -1e9;
  } else if (phase_ == Takeoff::kArm && ask) {
    // armed only while every stream the flight needs is arriving at its rate (the load
    // angles as they arrive: a payload on the ground is refused as slack until lifted);
    // refused (and retried) by the vehicle until its EKF is ready to arm
    prearm_ =
        check_before_arming(t, v.have_heartbeat, v.times, v.counts, c_.limits, &prearm_stream_);
    if (prearm_ == StopReason::kNone) {
      if (!guided) command(out, kDoSetMode, {1.0f, mode, 0, 0, 0, 0, 0});
      command(out, kArmDisarm, {1.0f, 0, 0, 0, 0, 0, 0});
    }
    last_ask_ = t;
  } else if ((phase_ == Takeoff::kClimb || phase_ == Takeoff::kSettle) && !guided) {
    // the pilot took the vehicle during the take-off: it is theirs, nothing more is asked
    return refuse(out, StopReason::kRefusedMode,
                  "refused: the vehicle left the guided mode during the take-off (custom mode " +
                      std::to_string(v.mode) + "): the pilot has it");
  } else if (phase_ == Takeoff::kClimb) {
    const double target = ground_z_ - c_.sitl_takeoff;
    const bool climbing = v.p_N.z() < ground_z_ - 0.5;
    if (!v.armed) {
      phase_ = Takeoff::kArm;  // it disarmed (no take-off in time): again
      out.actions.push_back({StartupAction::Kind::kForgetAck, nullptr, kTakeoff});
      v.acks.forget(kTakeoff);
    } else if (!climbing && v.acks.get(kTakeoff) != 0 && ask) {
      command(out, kTakeoff, {0, 0, 0, 0, 0, 0, static_cast<float>(c_.sitl_takeoff)});
      last_ask_ = t;
    }
    const bool steady = std::abs(v.p_N.z() - target) < 0.3 && std::abs(v.v_N.z()) < 0.2;
    if (!steady) steady_since_ = -1.0;
    if (steady && steady_since_ < 0.0) steady_since_ = t;
    if (steady && t - steady_since_ >= 2.0) {
      phase_ = Takeoff::kSettle;
      settle_from_ = t;
      out.actions.push_back({StartupAction::Kind::kResetThrottleEcho});
      v.throttle_echoes = 0;
      v.throttle_echo = 0.0;
      command(out, kMessageInterval,
              {static_cast<float>(mavlink::AttitudeTarget::kId),
               static_cast<float>(1e6 / c_.control_rate), 0, 0, 0, 0, 0});
    }
  } else if (phase_ == Takeoff::kSettle && t - settle_from_ >= kSettleTime) {
    return settle(t, v, out);
  } else if (phase_ == Takeoff::kSettle && ask) {
    command(out, kMessageInterval,
            {static_cast<float>(mavlink::AttitudeTarget::kId),
             static_cast<float>(1e6 / c_.control_rate), 0, 0, 0, 0, 0});
    last_ask_ = t;
  }
  return false;
}

// the settle's end: MOT_THST_HOVER, which ArduCopter learns with a 10 s time constant, read
// again; the hover thrust flown is the vehicle's own throttle (ATTITUDE_TARGET's thrust)
// measured over the settle, else the learned MOT_THST_HOVER, else the one flown before.
// true: refused
bool Startup::settle(double t, VehicleView& v, StartupStep& out) {
  double learned = -1.0;
  if (!rereading_) {
    out.actions.push_back({StartupAction::Kind::kForgetParam, "MOT_THST_HOVER"});
    v.params.forget("MOT_THST_HOVER");
    rereading_ = true;
    last_ask_ = -1e9;
  }
  if (t - last_ask_ >= 1.0) {
    out.actions.push_back({StartupAction::Kind::kRequestParam, "MOT_THST_HOVER"});
    last_ask_ = t;
  }
  const bool answered = v.params.get("MOT_THST_HOVER", learned);
  if (!answered && !(t - settle_from_ > kSettleTime + 3.0)) return false;
  takeoff_.settled = true;
  takeoff_.ground_z_m = ground_z_;
  takeoff_.height_m = c_.sitl_takeoff;
  takeoff_.done_after_s = t / c_.speedup;
  takeoff_.settle_s = kSettleTime;
  takeoff_.throttle_echoes = v.throttle_echoes;
  if (v.throttle_echoes > 0) takeoff_.hover_throttle_measured = v.throttle_echo;
  if (answered) takeoff_.mot_thst_hover_after = learned;
  const double hover = v.throttle_echoes >= 50 ? v.throttle_echo
                       : answered              ? learned
                                               : hover_thrust_;
  const std::string problem =
      check_hover(c_.hover, hover_thrust_, hover, "the hover throttle after the take-off");
  if (!problem.empty()) return refuse(out, StopReason::kRefusedTakeoff, "refused: " + problem);
  hover_thrust_ = hover;
  if (c_.read_params) params_hover_flown_ = hover;
  takeoff_.hover_thrust_flown = hover;
  phase_ = Takeoff::kDone;
  takeoff_done_at_ = t;
  return false;
}

// the start check: in the mode, armed, fresh data; the parameters come first (the take-off
// waits for them), then the take-off (which sets the mode itself, and arms only on fresh data)
void Startup::check(double t, const VehicleView& v, bool interrupted, StartupStep& out) {
  const char* stream = nullptr;
  const bool commandable = c_.dialect->commandable(v.mode);
  StopReason why =
      check_start(t, v.have_heartbeat, commandable, v.times, v.counts, c_.limits, &stream);
  // in the mode but not armed (or the custom mode not in force): nothing to command
  if (why == StopReason::kNone && !(v.armed && v.custom_mode_on && commandable))
    why = StopReason::kRefusedNotArmed;
  const bool takeoff_pending = phase_ != Takeoff::kDone;
  if ((why == StopReason::kNone || (why == StopReason::kRefusedMode && takeoff_pending)) &&
      !params_done_) {
    why = StopReason::kRefusedParams;
  } else if (takeoff_pending && phase_ <= Takeoff::kArm && prearm_ != StopReason::kNone) {
    why = prearm_;
    stream = prearm_stream_;
  } else if (takeoff_pending) {
    why = StopReason::kRefusedTakeoff;
  }
  if (why == StopReason::kNone) {
    out.outcome = StartupStep::Outcome::kStart;
    return;
  }
  out.missing = why;
  // the hand-over's own wait, after the take-off: fresh data within kHandOverWait
  const bool handover_late = !takeoff_pending && takeoff_done_at_ > 0.0 &&
                             t - takeoff_done_at_ > kHandOverWait * c_.speedup;
  if (interrupted)
    refuse(out, StopReason::kInterrupted, "interrupted before the start");
  else if (t > c_.start_timeout * c_.speedup || handover_late)
    refuse(out, why, refusal_text(why, stream, v));
}

std::string Startup::refusal_text(StopReason why, const char* stream, const VehicleView& v) const {
  const char* phases[] = {"setting the mode", "arming", "climbing", "settling", ""};
  switch (why) {
    case StopReason::kRefusedNoHeartbeat:
      return "refused: no heartbeat from " + c_.address;
    case StopReason::kRefusedMode:
      return "refused: the vehicle is in custom mode " + std::to_string(v.mode) + ", not " +
             c_.dialect->commanded_mode_name();
    case StopReason::kRefusedParams:
      return "refused: the vehicle did not report " + missing_params(v);
    case StopReason::kRefusedTakeoff:
      return std::string("refused: the take-off did not complete (still ") +
             phases[static_cast<int>(phase_)] + ")";
    case StopReason::kRefusedStaleData:
      return std::string("refused: the ") + (stream ? stream : "data") +
             " stopped arriving (latest older than the link timeout, or under " +
             std::to_string(c_.limits.start_min_rate).substr(0, 5) +
             " accepted a second, flight.start_min_rate)" +
             (phase_ <= Takeoff::kArm && c_.sitl_takeoff > 0.0 ? ": nothing armed"
              : takeoff_done_at_ > 0.0 ? " at the hand-over after the take-off"
                                       : "");
    default:
      return std::string(to_string(why)) +
             (stream ? std::string(" (") + stream + ")" : std::string());
  }
}

Vec3 start_here(Scenario& s, const Vec3& here_N, double yaw) {
  const Vec3 shift = here_N - s.initial.position_N;
  for (Vec3& w : s.route.waypoints) w += shift;
  s.initial.position_N = here_N;
  s.yaw = yaw;
  return shift;
}

std::string check_start_position(const Scenario& s, const Vec3& here_N, double tolerance) {
  const double offset = (here_N - s.initial.position_N).norm();
  if (!(offset > tolerance)) return "";
  return "refused: the vehicle is " + std::to_string(offset) +
         " m from simulation.initial.position (--start-here starts where it is)";
}

}  // namespace slung::flight
