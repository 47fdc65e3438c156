#pragma once
// The saturated 4th-order reference model of paper Sec. 4.5, eqs. (53)-(58).
//
//   x'''' = u                                                              (54)
//   tau1 = sat(k1 (x_d - x), v_max)                                        (55)
//   tau2 = sat(k2 (tau1 - x'), a_max)                                      (56)
//   tau3 = sat(k3 (tau2 - x''), j_max)                                     (57)
//   u    = k4 (tau3 - x''')                                                (58)
//
// with k4 = 4 zeta w0, k3 = (2 + 4 zeta^2) w0^2 / k4, k2 = 4 zeta w0^3 / (k4 k3),
// k1 = w0^4 / (k4 k3 k2), so that without saturation it is the linear filter (53):
// (s^2 + 2 zeta w0 s + w0^2)^2 x = w0^4 x_d. sat() limits the vector norm and keeps its
// direction (docs/model.md, choice 3), so a straight move stays straight.

#include <limits>

#include "slung/core/types.hpp"

namespace slung {

struct ReferenceModelParams {
  double omega0 = 1.0;  ///< w0 [rad/s]
  double zeta = 1.0;    ///< zeta [-]
  double v_max = 4.0;   ///< speed limit [m/s] (Table 1 speed set-point)
  double a_max = 7.0;   ///< acceleration limit [m/s^2] (Table 1)
  double j_max = 10.0;  ///< jerk limit [m/s^3]
  /// The cascade (54)-(58) alone does not honour its limits: its inner loops are
  /// underdamped, so |dr| and |ddr| overshoot v_max and a_max (measured: 2 % at zeta = 1,
  /// up to 12 % at zeta = 0.7), and with j_max small against a_max it can limit-cycle.
  /// With strict_limits (default) the state is projected back onto |dr| <= v_max,
  /// |ddr| <= a_max, |dddr| <= j_max after every sub-step, the outward parts of the higher
  /// derivatives removed at the boundary: hard limits, at the price of a small step in ddr
  /// when |dr| reaches v_max. false = the paper's cascade unchanged.
  bool strict_limits = true;
};

/// The cascade gains k1..k4 (below eq. (58)).
struct ReferenceGains {
  double k1, k2, k3, k4;
};
ReferenceGains reference_gains(double omega0, double zeta);

/// A reference sample handed to the controller: r and its first three derivatives (NED).
struct ReferenceSample {
  Vec3 r = Vec3::Zero();     ///< position [m]
  Vec3 dr = Vec3::Zero();    ///< velocity [m/s]
  Vec3 ddr = Vec3::Zero();   ///< acceleration [m/s^2]
  Vec3 dddr = Vec3::Zero();  ///< jerk [m/s^3]
};

/// vec * min(1, limit / |vec|): norm saturation keeping the direction.
Vec3 saturate_norm(const Vec3& vec, double limit);

class ReferenceModel {
 public:
  explicit ReferenceModel(const ReferenceModelParams& params = {});

  /// Start at rest at `position` [m].
  void reset(const Vec3& position);
  /// Start from a full state.
  void reset(const ReferenceSample& sample);

  /// Advance by dt [s] towards the waypoint target_N [m]: RK4 with sub-steps of at most
  /// max_substep [s]. Returns the sample at the end of the step.
  const ReferenceSample& update(const Vec3& target_N, double dt);

  const ReferenceSample& sample() const { return state_; }
  const ReferenceModelParams& params() const { return params_; }
  const ReferenceGains& gains() const { return gains_; }

  /// Project a state onto the limit set (strict_limits), see ReferenceModelParams.
  void enforce_limits(ReferenceSample& s) const;

  /// x'''' of (54) at a state for a target (exposed for tests).
  Vec3 snap(const ReferenceSample& s, const Vec3& target_N) const;

  static constexpr double kMaxSubstep = 0.005;  ///< [s]

 private:
  ReferenceModelParams params_;
  ReferenceGains gains_;
  ReferenceSample state_;
};

}  // namespace slung
