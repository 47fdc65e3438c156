#pragma once
// The backstepping tracking controller with integral action of paper Sec. 4 (Theorem 1):
//
//   z1 = p - r                                                               (20)
//   z2 = nu - alpha,  alpha_1:3 = dr - K1 z1                                 (21), (27)
//   F  = C_1:3,4:5 alpha_4:5 + G_1:3 - z1 + M_1:3,1:3 alpha'_1:3
//        + M_1:3,4:5 alpha'_4:5 - (K2 z2)_1:3 - w_hat                        (40)
//   M_a alpha'_4:5 = -D_a alpha_4:5 - C_a alpha_4:5 + gamma                  (38), (42)
//   w_hat' = rho H z2                                                        (32)
//
// with alpha'_1:3 = ddr - K1 H z2 + K1 K1 z1 (39) and the design model (17)-(19). K1 (3x3)
// and K2 (5x5) are general symmetric positive definite (docs/model.md, correction 3). The
// controller state is alpha_4:5 and w_hat; it is advanced once per update() with a step
// that treats the linear alpha_4:5 terms of (42) implicitly (backward Euler), so it stays
// stable at any rate even where M_a is as small as epsilon (theta_L near pi/2). As
// dt -> 0 it is exactly (42).

#include <cstdint>
#include <limits>

#include "slung/control/controller.hpp"
#include "slung/core/types.hpp"
#include "slung/model/params.hpp"

namespace slung {

struct BacksteppingGains {
  Mat3 K1 = Mat3::Identity();                                   ///< (3x3) SPD [1/s]
  Mat5 K2 = (Vec5() << 5, 5, 5, 1, 1).finished().asDiagonal();  ///< (5x5) SPD
  double rho = 1.0;       ///< wind-estimate gain rho of eq. (32)
  double epsilon = 1e-3;  ///< singularity-avoidance epsilon of eqs. (18)-(19) [kg m^2]
  /// |F| cap [N]; +inf = none (the paper's ideal force actuation).
  double force_limit = std::numeric_limits<double>::infinity();
};

class BacksteppingController {
 public:
  /// model: the parameters the controller believes (may differ from the plant's).
  BacksteppingController(const SlungParams& model, const BacksteppingGains& gains);

  /// Zero internal state, or start from a given wind estimate [N] and alpha_4:5 [rad/s].
  void reset(const Vec3& wind_estimate_N = Vec3::Zero(), const Vec2& alpha45 = Vec2::Zero());

  /// One control step of length dt [s]. Never throws, never allocates, never writes a
  /// non-finite number: on bad input it holds the last valid force and says why.
  ControlStatus update(const ControllerInput& input, double dt, ControllerOutput& output);

  const Vec3& wind_estimate() const { return w_hat_; }
  const Vec2& alpha45() const { return alpha45_; }
  const SlungParams& model() const { return model_; }
  const BacksteppingGains& gains() const { return gains_; }
  /// w_hat and alpha_4:5 (core/loop_state.hpp).
  void visit_state(StateVisitor& v) {
    v("w_hat", w_hat_);
    v("alpha45", alpha45_);
  }

 private:
  SlungParams model_;
  BacksteppingGains gains_;
  Vec3 w_hat_ = Vec3::Zero();
  Vec2 alpha45_ = Vec2::Zero();
  Vec3 last_force_ = Vec3::Zero();
};

/// Theorem 1 behind the interface.
class BacksteppingLaw final : public CopyableController<BacksteppingLaw> {
 public:
  BacksteppingLaw(const SlungParams& model, const BacksteppingGains& gains) : law_(model, gains) {}
  /// alpha_4:5 starts at the measured load rates, so that z2 = 0 at t = 0; w_hat at zero.
  void start(const ControllerInput& initial) override {
    law_.reset(Vec3::Zero(), initial.nu.tail<2>());
  }
  ControlStatus step(const ControllerInput& input, double dt, ControllerOutput& output) override {
    return law_.update(input, dt, output);
  }
  const char* name() const override { return "backstepping"; }
  void visit_state(StateVisitor& v) override { law_.visit_state(v); }
  const BacksteppingController& law() const { return law_; }

 private:
  BacksteppingController law_;
};

/// The registration of Theorem 1 (controller.type backstepping; its gains are controller.K1, K2,
/// ...).
ControllerPart backstepping_part();

}  // namespace slung
