#pragma once
// Delayed feedback of the measured load angles, paper eqs. (63)-(65):
//
//   x_r(t) =  G_d L sin(theta_L(t - tau_d)),  y_r(t) = -G_d L sin(phi_L(t - tau_d))   (63)
//   G_d = 0.325,  tau_d = 0.325 * 2 pi / w_d                                           (64)
//   xi_D = [x_r, y_r, 0, dx_r, dy_r, 0, ddx_r, ddy_r, 0]                               (65)
//
// Only the measured angles are used (no rates). The delay is a whole number D >= 1 of
// control steps (tau_d rounded to the nearest step). Because the signal is delayed, the
// samples around t - tau_d are already known on both sides, so its derivatives there come
// from a centred least-squares quadratic (Savitzky-Golay) over x[k-D-m .. k-D+m], causal:
// m = 1 is the plain central difference dx = (x[k-D+1] - x[k-D-1]) / 2dt,
// ddx = (x[k-D+1] - 2 x[k-D] + x[k-D-1]) / dt^2; a wider window (m <= D) filters encoder
// noise, which the second difference amplifies by 1/dt^2. x_r itself is the raw delayed
// sample, exactly (63).

#include <cstddef>
#include <vector>

#include "slung/core/loop_state.hpp"
#include "slung/core/types.hpp"
#include "slung/guidance/reference_model.hpp"

namespace slung {

/// tau_d of eq. (64) [s] for a damped swing frequency w_d [rad/s].
double default_feedback_delay(double omega_d);

/// The delay a DelayedFeedback applies for a requested delay [s] at period dt [s]: whole
/// periods, at least one.
std::size_t delay_steps_for(double delay, double dt);

class DelayedFeedback {
 public:
  /// gain G_d [-], delay tau_d [s], cable length L [m] of (63), control period dt [s], and
  /// the derivative fit's half window [s] (rounded to m >= 1 steps, at most D).
  /// max_delay [s]: the longest delay retune() may ask for (the ring is sized for it).
  DelayedFeedback(double gain, double delay, double length, double dt, double smoothing = 0.0,
                  double max_delay = 0.0);

  /// A new delay [s] and cable length [m] in flight (a retuned swing), cross-faded from the
  /// old ones over blend_time [s] (smoothstep; 0 = at once). False, and nothing changed, if
  /// the delay is beyond what the ring holds or shorter than the derivative fit's half
  /// window, or while an earlier cross-fade runs (unless blend_time is 0).
  bool retune(double delay, double length, double blend_time);
  bool fading() const { return fade_ < 1.0; }
  /// The shortest delay retune() accepts [s].
  double min_delay() const { return (static_cast<double>(m_) - 0.5) * dt_; }

  /// A new gain [-] and delay [s] at once, for the loop analysis: the history grows (its
  /// oldest sample repeated) if the delay needs more than it holds. Allocates then: not in a
  /// control step. False, nothing changed, for a non-finite gain or a delay not > 0.
  bool set_gain_and_delay(double gain, double delay);

  /// Fill the angle history with constant angles (the load as it hangs at the start).
  void reset(double phi, double theta);

  /// Push the angles measured at t_k [rad]; returns xi_D at t_k (as r, dr, ddr offsets).
  /// A non-finite measurement repeats the previous one.
  const ReferenceSample& update(double phi, double theta);

  /// The same with the stored quantity given directly: the cable direction's horizontal
  /// part (sin theta_L, -sin phi_L), or what dfm feeds back in its place.
  void reset_direction(const Vec2& s);
  const ReferenceSample& update_direction(const Vec2& s);

  const ReferenceSample& output() const { return out_; }
  std::size_t delay_steps() const { return delay_steps_; }
  std::size_t half_window() const { return m_; }
  double delay() const { return static_cast<double>(delay_steps_) * dt_; }
  /// The longest delay retune() accepts [s] (less half a step: it rounds to whole steps).
  /// The part of the history the next steps read (core/loop_state.hpp): the last D + m
  /// samples (with a retune fading, the longer of the two delays).
  void visit_state(StateVisitor& v);
  double max_delay() const { return (static_cast<double>(ring_.size() - m_ - 1) - 0.5) * dt_; }

 private:
  // xi_D from the history with a delay of D steps and cable length L
  ReferenceSample evaluate(std::size_t delay_steps, double length) const;

  double gain_, length_, dt_;
  std::size_t delay_steps_;
  std::size_t previous_delay_steps_ = 0;  // faded out after a retune
  double previous_length_ = 0.0;
  double fade_ = 1.0, fade_step_ = 1.0;
  std::size_t m_ = 1;
  std::size_t window_ = 1;  // m from the smoothing, before it is held to at most D
  std::vector<Vec2> ring_;  // (sin theta, -sin phi) history
  std::size_t head_ = 0;
  ReferenceSample out_;
};

}  // namespace slung
