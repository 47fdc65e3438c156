#pragma once
// The swing-damping reference generator of Fig. 14: the nominal reference xi (from the
// reference model) is input-shaped, xi_I = xi * I (62), and the delayed feedback of the
// measured load angles xi_D (63)-(65) is added through the sigmoid schedule (66)-(68):
//
//   xi = xi_I + S(p_k) xi_D
//
// Each part can be switched off: modes none, zv, zvd, ei, df, zv+df, zv+df+sigmoid, ...
// The shaper and the feedback delay are tuned from a cable length and damping ratio that
// may differ from the true plant's, so mistuning can be studied.

#include <optional>
#include <string>
#include <vector>

#include "slung/guidance/reference_model.hpp"
#include "slung/shaping/delayed_feedback.hpp"
#include "slung/shaping/input_shaper.hpp"
#include "slung/shaping/sigmoid_schedule.hpp"

namespace slung {

/// Which parts of Fig. 14 are active.
struct DampingMode {
  std::optional<ShaperType> shaper;  ///< none = no input shaping
  bool feedback = false;             ///< delayed feedback (63)-(65)
  bool sigmoid = false;              ///< schedule S(p_k) on the feedback (66)-(68)
  /// dfm: the delayed feedback on the oscillating part of the swing (the measured cable
  /// direction less the quasi-static one of the reference's acceleration, washed out of
  /// its slow drift), kept on in motion; replaces df and needs no schedule
  bool motion = false;

  bool operator==(const DampingMode&) const = default;
};

/// "none", "zv", "zvd", "ei", "df", "zv+df", "zv+df+sigmoid", "df+sigmoid", "dfm", "zv+dfm",
/// ... (parts in any order, joined by '+'). Returns nullopt for an unknown or contradictory
/// mode.
std::optional<DampingMode> parse_damping_mode(const std::string& text);
std::string to_string(const DampingMode& mode);
/// Every distinct mode in its canonical spelling: none, zv, zvd, ei, df, zv+df, ...
const std::vector<std::string>& damping_mode_names();
/// The grammar parse_damping_mode() reads, in words (for help and error messages).
const char* damping_mode_grammar();

/// The generator's parameters, every value concrete (resolve() derives them from a scenario's
/// damping block, where they may be left at auto).
struct SwingDampingParams {
  DampingMode mode;
  /// Cable length the generator is tuned for [m] (w_n, zeta and the feedback length follow
  /// from it when left at auto; informational here).
  double tuning_length = 4.2;
  /// Payload mass [kg] and cable damping d [N m s/rad] the tuning assumes (zeta of a
  /// retuned cable follows from them: swing_damping_ratio()).
  double tuning_mass = 0.25;
  double cable_damping = 0.0;
  /// The longest cable retune() may ask for, a multiple of tuning_length (the delay lines
  /// are sized for it).
  double max_retune_factor = 2.0;
  /// Swing natural frequency w_n the generator is tuned for [rad/s] (> 0).
  double omega_n = 1.5283;  // about sqrt(9.81 / 4.2), the Table 1 cable
  /// Swing damping ratio the shaper assumes [-] in [0, 1).
  double zeta = 0.0;
  double ei_tolerance = 0.05;    ///< V of the EI shaper [-]
  double feedback_gain = 0.325;  ///< G_d of (64) [-]
  double feedback_delay = 0.0;   ///< tau_d [s]; 0 = eq. (64) from omega_n, zeta
  double feedback_length = 4.2;  ///< L in (63) [m]
  double feedback_smoothing =
      0.1;  ///< half window of the derivative fit [s] (one step: central differences)
  SigmoidScheduleParams sigmoid;
  /// Time over which a mode switch in flight blends the parts in and out [s]
  /// (smoothstep); 0 = switch at once.
  double switch_time = 2.0;
  /// dfm: time constant of the washout that removes the slow drift (the steady drag
  /// deflection) from the oscillating part [s] (> 0)
  double motion_washout = 8.0;
  double gravity = 9.81;  ///< g [m/s^2] (dfm's quasi-static cable direction)
};

/// (sin theta_L, -sin phi_L), the quantity the delayed feedback stores (to first order the
/// horizontal part of n), of the cable direction a load hangs along at rest under a pivot
/// accelerating at a [m/s^2]: n = (g e_D - a) / |g e_D - a|.
Vec2 quasi_static_direction(const Vec3& acceleration_N, double gravity);

/// The swing's damping ratio zeta = d / (2 m_L L^2 w_n) (docs/model.md, choice 5) for a cable
/// length L [m], load mass m_L [kg], damping d [N m s/rad] and natural frequency w_n [rad/s].
double swing_damping_ratio(double length, double load_mass, double damping, double omega_n);

/// w_n = sqrt(g / L) (after eq. (61)) and zeta = swing_damping_ratio(L, m_L, d, w_n) for a
/// cable length L [m], load mass m_L [kg], damping d [N m s/rad] and gravity g [m/s^2].
void swing_tuning(double length, double load_mass, double damping, double gravity, double& omega_n,
                  double& zeta);

/// tau_d the generator's feedback uses before rounding [s]: feedback_delay, or eq. (64)
/// from omega_n and zeta when it is 0.
double effective_feedback_delay(const SwingDampingParams& params);
/// tau_d of eq. (64) at the damped swing frequency w_n sqrt(1 - zeta^2): the one rule that
/// resolve(), a retune and effective_feedback_delay() all use [s].
double tuned_feedback_delay(double omega_n, double zeta);

class SwingDampingGenerator {
 public:
  /// Allocates the delay lines once; dt is the control period [s].
  SwingDampingGenerator(const SwingDampingParams& params, double dt);

  /// Start at a constant reference with the load angles as they hang [rad].
  void reset(const ReferenceSample& initial, double phi, double theta);

  /// Switch the mode in flight. All parts keep running, so each new part has its history;
  /// the parts are blended in and out over switch_time, so r stays continuous.
  void set_mode(const DampingMode& mode);

  /// Retune in flight to a cable length [m] and payload mass [kg] (identified by the swing
  /// estimator): w_n = sqrt(g / L), zeta, tau_d of eq. (64) and the feedback's L follow, as
  /// the scenario's auto would give them; the shapers and the delayed feedback cross-fade
  /// from the old tuning over switch_time (blend false: at once). False, and nothing
  /// changed, for a length outside (0, max_retune_factor * the configured one] or a
  /// non-finite value.
  bool retune(double length, double load_mass, bool blend = true);
  /// Back to the tuning it was built with, exactly (at once).
  void restore_tuning();

  /// Whether the load angles are measured now. While they are not (a sensor dropout) the
  /// delayed feedback fades out over switch_time, and back in once they return.
  void set_feedback_available(bool available) { feedback_available_ = available; }

  /// One control step: the nominal sample and its snap, the measured load angles [rad].
  const ReferenceSample& update(const ReferenceSample& nominal, const Vec3& snap, double phi,
                                double theta);

  const ReferenceSample& output() const { return out_; }
  const ReferenceSample& shaped() const { return shaped_; }      ///< xi_I (blend of shapers)
  const ReferenceSample& feedback() const { return feedback_; }  ///< xi_D (before weighting)
  /// dfm's input: the oscillating part of the cable direction after the washout (x, y)
  const Vec2& oscillation() const { return washed_; }
  /// Weight of xi_D in the output: S(p_k) with the schedule, 1 without it, 0 without df.
  double schedule_gain() const { return gain_; }
  const DampingMode& mode() const { return mode_; }
  const SwingDampingParams& params() const { return params_; }
  const ShaperImpulses& impulses(ShaperType type) const;
  double feedback_delay() const { return feedback_filter_.delay(); }
  /// Scale the weight of xi_D (df and dfm) by k from now on (1 as built): the loop analysis
  /// finds its operating point with the feedback off, at 0.
  void scale_feedback(double k) { feedback_scale_ = k; }
  /// G_d [-] and tau_d [s] of df and dfm at once (DelayedFeedback::set_gain_and_delay; for
  /// the loop analysis, allocates). False, nothing changed, if refused.
  bool set_feedback(double gain, double delay);
  /// The state the loop carries through the feedback (core/loop_state.hpp): the angle
  /// history of df, and dfm's washout and history, of those the mode uses (the shapers act
  /// on the reference only).
  void visit_state(StateVisitor& v);

 private:
  void finish_blends();  // every part at its mode's target weight

  static constexpr int kShapers = 3;  // ZV, ZVD, EI
  SwingDampingParams params_;
  SwingDampingParams initial_;  // as built (restore_tuning())
  double max_length_;           // what the delay lines hold
  DampingMode mode_;
  double dt_;
  InputShaper shapers_[kShapers];
  DelayedFeedback feedback_filter_;
  DelayedFeedback motion_filter_;  // dfm: fed the washed-out oscillation
  SigmoidSchedule schedule_;
  // blend progress in [0, 1] of each shaper, of the feedback and of the schedule
  double blend_shaper_[kShapers] = {0.0, 0.0, 0.0};
  double blend_feedback_ = 0.0, blend_sigmoid_ = 0.0, blend_motion_ = 0.0;
  double washout_alpha_ = 1.0;
  Vec2 osc_previous_ = Vec2::Zero(), washed_ = Vec2::Zero();
  bool feedback_available_ = true;
  ReferenceSample shaped_, feedback_, out_;
  double gain_ = 0.0;
  double feedback_scale_ = 1.0;
};

}  // namespace slung
