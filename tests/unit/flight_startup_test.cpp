// fly's start-up state machine (flight/startup.hpp) and the bridge's pure safety functions
// (flight/safety.hpp) on scripted inputs: what the link would have seen, tick by tick, and
// the messages and verdicts that must come out. No socket, no clock. Comparisons are exact:
// the state machine passes values through without arithmetic, and the scripted times stay
// at least one 5 ms tick off each threshold they cross.

#include <gtest/gtest.h>

#include <cmath>
#include <cstring>
#include <string>

#include "slung/flight/dialect.hpp"
#include "slung/io/mavlink.hpp"
#include "slung/flight/safety.hpp"
#include "slung/flight/startup.hpp"

namespace slung::flight {
namespace {

using Kind = StartupAction::Kind;
using Outcome = StartupStep::Outcome;

std::array<char, 16> id(const char* name) {
  std::array<char, 16> a{};
  std::memcpy(a.data(), name, std::strlen(name));
  return a;
}

// a vehicle streaming everything at 50 Hz, its latest samples 10 ms old
VehicleView streaming(double t, std::uint32_t mode, bool armed) {
  VehicleView v;
  v.have_heartbeat = true;
  v.mode = mode;
  v.armed = armed;
  v.custom_mode_on = true;
  v.times = LinkTimes{t - 0.01, t - 0.01, t - 0.01};
  v.times.load_arrived = t - 0.01;
  v.counts = StreamCounts{50, 50, 50, 50, 0};
  return v;
}

bool has_command(const StartupStep& s, std::uint16_t command) {
  for (const StartupAction& a : s.actions)
    if (a.kind == Kind::kCommand && a.command == command) return true;
  return false;
}

constexpr std::uint32_t kGuided = 4, kStabilize = 0, kLoiter = 5;
const HoverLimits kHover{safety::kHoverThrottleArduPilot, 0.05, 0.95, 1.5};

class FlightStartupScript : public ::testing::Test {
 protected:
  StartupConfig config(double takeoff, bool read_params = false) {
    StartupConfig c;
    c.dialect = dialect_.get();
    c.address = "udp:127.0.0.1:14550";
    c.read_params = read_params;
    c.sitl_takeoff = takeoff;
    c.start_timeout = 180.0;
    c.limits = SafetyLimits{0.5, 45.0};
    c.hover = kHover;
    return c;
  }
  // one tick every 5 ms, as fly runs them
  StartupStep tick(Startup& st, const VehicleView& v) {
    const StartupStep s = st.step(i_, t_, v, false);
    ++i_;
    t_ += 0.005;
    return s;
  }
  // ticks with the same view until `until` [s]; the last step
  StartupStep run_until(Startup& st, double until, VehicleView& v) {
    StartupStep s;
    while (t_ < until) {
      const double dt = t_ - (v.times.state + 0.01);
      v.times.state += dt, v.times.attitude += dt, v.times.load += dt, v.times.load_arrived += dt;
      s = tick(st, v);
      if (s.outcome != Outcome::kWait) break;
    }
    return s;
  }
  // a SITL (SIM_SPEEDUP answers) in GUIDED, on fresh data
  VehicleView sitl(bool armed) {
    VehicleView v = streaming(t_, kGuided, armed);
    v.params.set(id("SIM_SPEEDUP"), 1.0);
    return v;
  }
  std::unique_ptr<AutopilotDialect> dialect_ = make_dialect(FlightParams::Autopilot::kArduPilot, 4);
  int i_ = 0;
  double t_ = 0.0;
};

TEST_F(FlightStartupScript, AGoodTakeoffSetsTheModeArmsClimbsSettlesAndStarts) {
  Startup st(config(5.0), 0.5);
  ASSERT_EQ(st.phase(), Startup::Takeoff::kMode);
  // a SITL in STABILIZE, disarmed, on the ground: SIM_SPEEDUP answers, DO_SET_MODE is asked
  VehicleView v = streaming(t_, kStabilize, false);
  v.params.set(id("SIM_SPEEDUP"), 1.0);
  StartupStep s = tick(st, v);
  EXPECT_EQ(s.outcome, Outcome::kWait);
  ASSERT_TRUE(has_command(s, 176));
  for (const StartupAction& a : s.actions)
    if (a.command == 176) {
      EXPECT_EQ(a.args[0], 1.0f);
      EXPECT_EQ(a.args[1], 4.0f);  // GUIDED
    }
  EXPECT_EQ(s.missing, StopReason::kRefusedTakeoff);
  // asked again only after 1 s
  EXPECT_FALSE(has_command(tick(st, v), 176));
  // in GUIDED: arm, once a second, on fresh data
  v.mode = kGuided;
  tick(st, v);
  EXPECT_EQ(st.phase(), Startup::Takeoff::kArm);
  s = run_until(st, 1.0, v);
  s = tick(st, v);
  EXPECT_TRUE(has_command(s, 400));
  EXPECT_FALSE(has_command(s, 176));  // in the mode already
  // armed: the take-off to 5 m, until the vehicle climbs
  v.armed = true;
  tick(st, v);
  EXPECT_EQ(st.phase(), Startup::Takeoff::kClimb);
  s = tick(st, v);
  ASSERT_TRUE(has_command(s, 22));
  for (const StartupAction& a : s.actions)
    if (a.command == 22) {
      EXPECT_EQ(a.args[6], 5.0f);
    }
  // at 5 m, still: after 2 s the settle begins, asking for the vehicle's throttle
  v.p_N = Vec3(0.0, 0.0, -5.0);
  s = run_until(st, 10.0, v);
  EXPECT_EQ(st.phase(), Startup::Takeoff::kSettle);
  // 10 s of settle with the vehicle's throttle at 0.45: MOT_THST_HOVER is read again
  v.throttle_echoes = 500;
  v.throttle_echo = 0.45;
  // the settle ends at about 13 s: MOT_THST_HOVER is asked for again
  s = run_until(st, 14.0, v);
  EXPECT_EQ(s.outcome, Outcome::kWait);
  v.params.set(id("MOT_THST_HOVER"), 0.44);
  s = tick(st, v);
  EXPECT_EQ(s.outcome, Outcome::kStart);
  EXPECT_EQ(st.phase(), Startup::Takeoff::kDone);
  // the measured throttle is flown (500 echoes, over the 50 that make it a measurement)
  EXPECT_EQ(st.hover_thrust(), 0.45);
  const TakeoffReport& r = st.takeoff();
  EXPECT_TRUE(r.settled);
  EXPECT_EQ(r.ground_z_m, 0.0);
  EXPECT_EQ(r.height_m, 5.0);
  EXPECT_EQ(r.mot_thst_hover_after.value_or(-1.0), 0.44);
  EXPECT_EQ(r.hover_thrust_flown.value_or(-1.0), 0.45);
}

TEST_F(FlightStartupScript, StaleLoadAnglesBeforeArmingArmNothingAndRefuse) {
  Startup st(config(5.0), 0.5);
  VehicleView v = sitl(false);
  // the payload's fixes stopped 0.9 s before: nothing is armed, ever
  v.times.load_arrived = -0.9;
  v.counts.load_arrived = 0;
  StartupStep s;
  bool armed_asked = false;
  for (; t_ < 200.0 && s.outcome == Outcome::kWait; t_ += 0.5) {
    const double dt = t_ - (v.times.state + 0.01);
    v.times.state += dt, v.times.attitude += dt, v.times.load += dt;
    s = st.step(i_++, t_, v, false);
    armed_asked = armed_asked || has_command(s, 400);
  }
  EXPECT_FALSE(armed_asked);
  ASSERT_EQ(s.outcome, Outcome::kRefuse);
  EXPECT_GT(t_, 180.0);  // at the start timeout, not before
  EXPECT_EQ(s.refusal, StopReason::kRefusedStaleData);
  EXPECT_EQ(exit_code(s.refusal), 3);
  EXPECT_EQ(s.text,
            "refused: the load angles stopped arriving (latest older than the link timeout, or "
            "under 5.000 accepted a second, flight.start_min_rate): nothing armed");
}

TEST_F(FlightStartupScript, AModeChangeDuringTheTakeoffEndsIt) {
  Startup st(config(5.0), 0.5);
  VehicleView v = sitl(false);
  tick(st, v);
  v.armed = true;
  tick(st, v);
  ASSERT_EQ(st.phase(), Startup::Takeoff::kClimb);
  // the pilot switches to LOITER: refused at once, nothing more is asked
  v.mode = kLoiter;
  const StartupStep s = tick(st, v);
  ASSERT_EQ(s.outcome, Outcome::kRefuse);
  EXPECT_TRUE(s.actions.empty());
  EXPECT_EQ(s.refusal, StopReason::kRefusedMode);
  EXPECT_EQ(s.text,
            "refused: the vehicle left the guided mode during the take-off (custom mode 5): the "
            "pilot has it");
}

TEST_F(FlightStartupScript, ArmedAlreadySkipsTheTakeoff) {
  Startup st(config(5.0), 0.5);
  const VehicleView v = sitl(true);
  const StartupStep s = tick(st, v);
  EXPECT_EQ(s.outcome, Outcome::kStart);
  EXPECT_TRUE(st.takeoff().skipped);
  EXPECT_TRUE(s.actions.empty());
}

TEST_F(FlightStartupScript, ASimSpeedupThatIsNoSitlsIsRefused) {
  Startup st(config(5.0), 0.5);
  VehicleView v = streaming(t_, kGuided, false);
  v.params.set(id("SIM_SPEEDUP"), 0.0);
  const StartupStep s = tick(st, v);
  ASSERT_EQ(s.outcome, Outcome::kRefuse);
  EXPECT_EQ(s.refusal, StopReason::kRefusedParams);
  EXPECT_FALSE(has_command(s, 176));
  EXPECT_FALSE(has_command(s, 400));
}

TEST_F(FlightStartupScript, WithoutTakeoffItStartsOnFreshDataArmedInTheMode) {
  Startup st(config(0.0), 0.5);
  ASSERT_EQ(st.phase(), Startup::Takeoff::kDone);
  VehicleView v = streaming(t_, kStabilize, true);
  StartupStep s = tick(st, v);
  EXPECT_EQ(s.missing, StopReason::kRefusedMode);
  v.mode = kGuided;
  v.armed = false;
  EXPECT_EQ(tick(st, v).missing, StopReason::kRefusedNotArmed);
  v.armed = true;
  v.counts.load = 2;  // arriving at 2 a second where 5 are asked for
  EXPECT_EQ(tick(st, v).missing, StopReason::kRefusedStaleData);
  v.counts.load = 50;
  s = tick(st, v);
  EXPECT_EQ(s.outcome, Outcome::kStart);
  EXPECT_EQ(s.missing, StopReason::kNone);
  EXPECT_TRUE(s.actions.empty());  // ArduPilot: no set-points before the start
}

TEST_F(FlightStartupScript, NoHeartbeatIsRefusedAtTheStartTimeoutAndASignalAtOnce) {
  StartupConfig c = config(0.0);
  c.start_timeout = 10.0;
  c.speedup = 2.0;  // the start-up clock runs at twice the wall's: 10 s wall are t = 20
  Startup st(c, 0.5);
  VehicleView none;
  EXPECT_EQ(st.step(0, 19.9, none, false).outcome, Outcome::kWait);
  const StartupStep s = st.step(1, 20.1, none, false);
  ASSERT_EQ(s.outcome, Outcome::kRefuse);
  EXPECT_EQ(s.text, "refused: no heartbeat from udp:127.0.0.1:14550");
  Startup st2(c, 0.5);
  const StartupStep i = st2.step(0, 1.0, none, true);
  EXPECT_EQ(i.refusal, StopReason::kInterrupted);
  EXPECT_EQ(i.text, "interrupted before the start");
}

TEST_F(FlightStartupScript, ReadParamsFliesMotThstHoverAndRefusesAClimbRateGuidOptions) {
  Startup st(config(0.0, true), 0.5);
  VehicleView v = streaming(t_, kGuided, true);
  // asked on the first tick (and each 100th) until answered
  StartupStep s = tick(st, v);
  int asked = 0;
  for (const StartupAction& a : s.actions) asked += a.kind == Kind::kRequestParam;
  EXPECT_EQ(asked, 5);  // MOT_THST_HOVER, GUID_OPTIONS, ATC_ANGLE_BOOST, ANGLE_BOOST, GUID_TIMEOUT
  EXPECT_EQ(s.missing, StopReason::kRefusedParams);
  v.params.set(id("MOT_THST_HOVER"), 0.4);
  v.params.set(id("GUID_OPTIONS"), 8.0);
  v.params.set(id("ATC_ANGLE_BOOST"), 0.0);
  v.params.set(id("ANGLE_BOOST"), 0.0);
  v.params.set(id("GUID_TIMEOUT"), 3.0);
  s = tick(st, v);
  EXPECT_EQ(s.outcome, Outcome::kStart);
  EXPECT_EQ(st.hover_thrust(), 0.4);
  EXPECT_EQ(st.params_hover_flown().value_or(-1.0), 0.4);
  EXPECT_EQ(st.params_reported().size(), 5u);
  // GUID_OPTIONS without bit 3: ArduCopter would read the thrust as a climb rate
  Startup bad(config(0.0, true), 0.5);
  v.params.set(id("GUID_OPTIONS"), 0.0);
  s = bad.step(0, 0.0, v, false);
  ASSERT_EQ(s.outcome, Outcome::kRefuse);
  EXPECT_EQ(s.text,
            "refused: GUID_OPTIONS = 0 lacks bit 3 (8): ArduCopter would read slung's thrust as a "
            "climb rate");
}

TEST(FlightStartup, Px4StreamsLevelHoverSetpointsEveryFourthTickOnFreshState) {
  const auto px4 = make_dialect(FlightParams::Autopilot::kPx4, 0);
  StartupConfig c;
  c.dialect = px4.get();
  c.hover = {safety::kHoverThrottlePx4, 0.05, 0.95, 1.5};
  Startup st(c, 0.5);
  VehicleView v = streaming(1.0, 3u << 16, true);  // POSCTL
  int sent = 0;
  for (int i = 0; i < 8; ++i) {
    const StartupStep s = st.step(i, 1.0, v, false);
    EXPECT_EQ(s.missing, StopReason::kRefusedMode);
    for (const StartupAction& a : s.actions) sent += a.kind == Kind::kHoverSetpoint;
  }
  EXPECT_EQ(sent, 2);
  // stale state: nothing to follow is sent
  v.times.state = 0.0;
  EXPECT_TRUE(st.step(8, 1.0, v, false).actions.empty());
  // OFFBOARD: it starts
  v.times.state = 0.99;
  v.mode = 6u << 16;
  EXPECT_EQ(st.step(9, 1.0, v, false).outcome, Outcome::kStart);
}

TEST(FlightStartup, StartHereMovesTheMissionOntoTheVehicle) {
  Scenario s;
  s.initial.position_N = Vec3(0.0, 0.0, -10.0);
  s.route.waypoints = {Vec3(20.0, 0.0, -10.0)};
  const Vec3 here(3.0, 4.0, -12.0);
  // where the mission is defined: 5.385 m off, beyond a 2 m tolerance
  EXPECT_EQ(check_start_position(s, here, 2.0),
            "refused: the vehicle is 5.385165 m from simulation.initial.position (--start-here "
            "starts where it is)");
  const Vec3 shift = start_here(s, here, 0.5);
  EXPECT_EQ(shift, Vec3(3.0, 4.0, -2.0));
  EXPECT_EQ(s.route.waypoints[0], Vec3(23.0, 4.0, -12.0));
  EXPECT_EQ(s.initial.position_N, here);
  EXPECT_EQ(s.yaw, 0.5);
  EXPECT_EQ(check_start_position(s, here, 2.0), "");
}

TEST(FlightStartup, HoverChecksNameTheValueAndTheRange) {
  EXPECT_EQ(check_hover(kHover, 0.5, 0.5, "x"), "");
  EXPECT_EQ(check_hover(kHover, 0.5, 0.06, "MOT_THST_HOVER").substr(0, 57),
            "MOT_THST_HOVER = 0.060000 is outside [0.125000, 0.687500]");
  EXPECT_NE(check_hover(kHover, 0.3, 0.46, "x").find("more than a factor 1.5"), std::string::npos);
  EXPECT_EQ(check_hover(kHover, 0.3, 0.44, "x"), "");  // 0.44 < 0.3 x 1.5
  EXPECT_NE(check_hover(kHover, 0.5, std::nan(""), "x"), "");
  EXPECT_NE(check_params(kHover, 0.5, 0.5, 8.0, 1.0).find("ATC_ANGLE_BOOST"), std::string::npos);
  EXPECT_EQ(check_params(kHover, 0.5, 0.5, 8.0 + 4.0, 0.0), "");
}

// ---- the bridge's pure safety functions -------------------------------------------------------

TEST(FlightSafety, TheSwingLimitBeforeASetpointTakesTheLargerOfEstimateAndFreshEncoders) {
  const SafetyLimits lim{0.5, 45.0};
  EXPECT_EQ(check_setpoint_swing(40.0, false, 50.0, lim), StopReason::kNone);  // stale encoders
  EXPECT_EQ(check_setpoint_swing(40.0, true, 50.0, lim), StopReason::kSwingLimit);
  EXPECT_EQ(check_setpoint_swing(46.0, false, 0.0, lim), StopReason::kSwingLimit);
  EXPECT_EQ(check_setpoint_swing(45.0, true, 45.0, lim), StopReason::kNone);  // at the limit
  EXPECT_EQ(check_setpoint_swing(std::nan(""), true, 1.0, lim), StopReason::kSwingLimit);
}

TEST(FlightSafety, AStepStopsOnTheLinkThenTheVehicleThenADisarm) {
  const SafetyLimits lim{0.5, 45.0, 3.0};
  const LinkTimes fresh{9.9, 9.9, 9.9};
  EXPECT_EQ(check_step(10.0, fresh, 1.0, false, 9.0, true, true, lim), StopReason::kNone);
  EXPECT_EQ(check_step(10.0, LinkTimes{9.0, 9.9, 9.9}, 1.0, false, 0.0, false, false, lim),
            StopReason::kStateTimeout);
  EXPECT_EQ(check_step(10.0, fresh, 1.0, false, 6.0, true, true, lim), StopReason::kHeartbeatLost);
  EXPECT_EQ(check_step(10.0, fresh, 1.0, false, 9.0, false, false, lim), StopReason::kModeChange);
  EXPECT_EQ(check_step(10.0, fresh, 1.0, false, 9.0, true, false, lim), StopReason::kDisarmed);
}

TEST(FlightSafety, TheHandOverHoldsOnlyAVehicleStillOursInTheModeWithFreshState) {
  const SafetyLimits lim{0.5, 45.0};
  HandOverState h;
  h.stop = StopReason::kCompleted;
  h.flying_in_mode = true;
  h.state_age = 0.02;
  EXPECT_EQ(hand_over(h, lim), HandOver::kHold);
  HandOverState x = h;
  x.hold_on_stop = false;
  EXPECT_EQ(hand_over(x, lim), HandOver::kNoHoldAsked);
  for (StopReason r : {StopReason::kModeChange, StopReason::kStateTimeout, StopReason::kBadState,
                       StopReason::kHeartbeatLost, StopReason::kDisarmed}) {
    x = h;
    x.stop = r;
    EXPECT_FALSE(hands_over(r)) << to_string(r);
    EXPECT_EQ(hand_over(x, lim), HandOver::kNotOurs) << to_string(r);
  }
  for (StopReason r : {StopReason::kSwingLimit, StopReason::kDiverged, StopReason::kInterrupted,
                       StopReason::kLoadTimeout, StopReason::kBadLoad, StopReason::kImuTimeout,
                       StopReason::kBadImu, StopReason::kLoopOverrun})
    EXPECT_TRUE(hands_over(r)) << to_string(r);
  x = h;
  x.flying_in_mode = false;
  EXPECT_EQ(hand_over(x, lim), HandOver::kLeftMode);
  // a mode-change hold (PX4) needs a heartbeat after the stop, and waits for one
  x = h;
  x.needs_heartbeat_after_stop = true;
  EXPECT_TRUE(hand_over_waits(x));
  EXPECT_EQ(hand_over(x, lim), HandOver::kLeftMode);
  x.heartbeat_after_stop = true;
  EXPECT_EQ(hand_over(x, lim), HandOver::kHold);
  EXPECT_FALSE(hand_over_waits(h));
  // fresh: no older than kHoldAge (0.25 s, under the 0.5 s link timeout), none refused since
  x = h;
  x.state_age = 0.26;
  EXPECT_EQ(hand_over(x, lim), HandOver::kNoFreshState);
  x.state_age = 0.25;
  EXPECT_EQ(hand_over(x, lim), HandOver::kHold);
  x.state_age = std::nan("");
  EXPECT_EQ(hand_over(x, lim), HandOver::kNoFreshState);
  x = h;
  x.state_rejected = true;
  EXPECT_EQ(hand_over(x, lim), HandOver::kNoFreshState);
  x = h;
  x.link_closed = true;
  EXPECT_EQ(hand_over(x, lim), HandOver::kNoFreshState);
  x.state_age = 0.1;
  x.link_closed = false;
  EXPECT_EQ(hand_over(x, SafetyLimits{0.05, 45.0}), HandOver::kNoFreshState);  // the link timeout
}

TEST(FlightDialect, EachAutopilotCommandsInItsOwnMode) {
  const auto ap = make_dialect(FlightParams::Autopilot::kArduPilot, 20);
  const auto px4 = make_dialect(FlightParams::Autopilot::kPx4, 20);
  EXPECT_TRUE(ap->commandable(20));
  EXPECT_FALSE(ap->commandable(4));
  EXPECT_EQ(ap->commanded_mode_name(), "the guided mode 20");
  EXPECT_TRUE(px4->commandable(6u << 16));
  EXPECT_TRUE(px4->commandable((6u << 16) | 0xFF00FFFFu));  // only the main mode counts
  EXPECT_FALSE(px4->commandable(20));
  EXPECT_FALSE(ap->hold().mode_change);
  EXPECT_TRUE(px4->hold().mode_change);
  EXPECT_EQ(px4->hold().set_mode[1], 4.0f);  // AUTO
  EXPECT_EQ(px4->hold().set_mode[2], 3.0f);  // LOITER
  EXPECT_EQ(px4->sitl_heartbeat(true).custom_mode, 6u << 16);
  EXPECT_EQ(ap->sitl_heartbeat(false).custom_mode, 20u);
  EXPECT_EQ(ap->hover_throttle_range().hi, 0.6875);
  EXPECT_EQ(px4->hover_throttle_range().hi, 0.8);
}

}  // namespace
}  // namespace slung::flight
