#pragma once
// ArduPilot's slung-payload law (libraries/AP_Scripting/applets/copter-slung-payload.lua,
// Copter 4.6; docs/benchmarks.md), added to the cascaded position controller it runs on
// (cascade_pid.hpp). The payload's position x_L and velocity v_L come from a GNSS on the
// payload, as the script's GLOBAL_POSITION_INT does (slung's sensors.payload model, or
// derived from the load angles where there is none), read at payload_rate. At each payload
// sample k (period h):
//
//   a_L    = (v_L,k - v_L,k-1) / h                         raw difference, held between samples
//   o_rest += (x_L - p - o_rest) h / (h + TC / (2 pi))      resting offset (horizontal)
//   valid  = |v_L,xy| <= 1 m/s and |o_rest,xy| <= dist_max  (the script tests the payload's
//                                                            raw velocity: see the notes)
// and every control step (the script runs at 100 Hz; here at the control rate), horizontal:
//
//   v_off = -VEL_P a_L,xy - WP_POS_P (p_off + (valid ? o_rest : 0)),   p_off' = v_off
//
// AC_PosControl takes these as offset targets and shapes the offset it flies toward them
// with its acceleration and jerk limits (shape_pos_vel_accel): here the flown offset
// follows the targets p_off, v_off as a critically damped kinematic follower (velocity gain
// k = shaping_jerk / shaping_accel, position gain k^2 / 4), its acceleration limited to
// shaping_accel and its jerk to shaping_jerk. The position controller flies r + p_flown
// with velocity dr + v_flown and acceleration ddr + a_flown.
// Control runs only while the payload is within dist_max horizontally; otherwise the
// script sends nothing, AC_PosControl keeps integrating the last targets and drops them
// after 3 s. A step changes the law's state only when it succeeds.

#include "slung/control/cascade_pid.hpp"

namespace slung {

struct ArduPilotSlungParams {
  double vel_p = 0.5;            ///< SLUP_VEL_P: payload acceleration -> velocity offset [s]
  double wp_pos_p = 0.05;        ///< SLUP_WP_POS_P: return to the waypoint [1/s]
  double rest_offset_tc = 10.0;  ///< SLUP_RESTOFS_TC: resting-offset filter constant [s]
  double dist_max = 15.0;        ///< SLUP_DIST_MAX: control only within this [m] (0: never valid)
  double payload_rate = 10.0;    ///< payload position messages [Hz] (the script expects 10 Hz)
  double shaping_accel = 2.5;    ///< offset shaping acceleration limit [m/s^2] (WPNAV_ACCEL)
  double shaping_jerk = 5.0;     ///< offset shaping jerk limit [m/s^3] (PSC_JERK_XY)
};

class ArduPilotSlungLaw final : public CopyableController<ArduPilotSlungLaw> {
 public:
  ArduPilotSlungLaw(const SlungParams& model, const CascadeGains& gains,
                    const ArduPilotSlungParams& params);
  void start(const ControllerInput& initial) override;
  ControlStatus step(const ControllerInput& input, double dt, ControllerOutput& output) override;
  const char* name() const override { return "ardupilot_slung"; }
  double sample_period() const override { return 1.0 / params_.payload_rate; }
  bool reads_payload() const override { return true; }
  /// The cascade's state and the script's offsets, shaped offsets and payload filter
  /// (core/loop_state.hpp).
  void visit_state(StateVisitor& v) override {
    pid_.visit_state(v);
    // the offsets are horizontal (their z stays 0: not a state)
    Vec2 p_off = s_.p_off.head<2>(), v_off = s_.v_off.head<2>();
    v("p_off", p_off);
    v("v_off", v_off);
    if (v.writes()) {
      s_.p_off.head<2>() = p_off;
      s_.v_off.head<2>() = v_off;
    }
    v("p_fly", s_.p_fly);
    v("v_fly", s_.v_fly);
    v("a_fly", s_.a_fly);
    v("a_L", s_.a_L);
    v("last_v_L", s_.last_v_L);
    v("rest", s_.rest);
  }
  /// The horizontal position offset p_off and velocity offset v_off [m, m/s] (z = 0).
  const Vec3& position_offset() const { return s_.p_off; }
  const Vec3& velocity_offset() const { return s_.v_off; }
  /// The offset the position controller flies (shaped toward the targets) [m].
  const Vec3& flown_offset() const { return s_.p_fly; }
  const Vec3& payload_acceleration() const { return s_.a_L; }
  /// The resting offset (low-passed vehicle-to-payload offset) and whether it is valid.
  const Vec3& resting_offset() const { return s_.rest; }
  bool resting_offset_valid() const { return s_.rest_valid; }

 private:
  /// Everything the law remembers between steps; a step works on a copy and keeps it only
  /// when it succeeds.
  struct State {
    Vec3 p_off = Vec3::Zero(), v_off = Vec3::Zero();                        // the script's targets
    Vec3 p_fly = Vec3::Zero(), v_fly = Vec3::Zero(), a_fly = Vec3::Zero();  // shaped, flown
    Vec3 a_L = Vec3::Zero(), last_v_L = Vec3::Zero();  // payload acceleration, last velocity
    Vec3 rest = Vec3::Zero();                          // resting offset
    bool rest_valid = false, in_range = true, have_sample = false;
    double next_sample_t = 0.0, last_sample_t = 0.0, last_sent_t = 0.0;
  };
  SlungParams model_;
  ArduPilotSlungParams params_;
  CascadePid pid_;
  State s_;
  Vec3 last_force_ = Vec3::Zero();
};

/// The registration of controller.type ardupilot_slung and its fields controller.ardupilot_slung.*
/// (on controller.pid.*).
ControllerPart ardupilot_slung_part();

}  // namespace slung
