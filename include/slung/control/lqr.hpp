#pragma once
// The textbook baseline: a discrete linear-quadratic regulator on the UAV + load model of
// eq. (12) linearized about hover (model/linearization.hpp), with integral action on the
// position error for the unknown wind force. State and input:
//
//   x = [p - r, phi_L, theta_L, v - dr, dphi_L, dtheta_L, xi],  xi_{k+1} = xi_k + T (p - r)
//   F = m (ddr - g e3) - K x       (m = m_c + m_L; ddr fed forward)
//
// K minimizes sum x^T Q x + u^T R u on the ZOH discretization at the control period, with
// Bryson's rule Q = diag(1 / x_max^2), R = I / (f_max m g)^2 (core/riccati.hpp). The
// integral is held within |xi| <= integral_limit (anti-windup). The wind estimate reported
// is the integral's force K_xi xi.

#include <Eigen/Core>

#include "slung/control/controller.hpp"

namespace slung {

/// Bryson's-rule weights: the largest acceptable value of each state and of the force.
struct LqrWeights {
  double position = 0.5;         ///< [m]
  double velocity = 1.0;         ///< [m/s]
  double angle_deg = 10.0;       ///< load angle [deg]
  double rate_deg = 30.0;        ///< load-angle rate [deg/s]
  double integral = 2.0;         ///< integral of the position error [m s]
  double force_fraction = 0.15;  ///< force deviation from hover, as a fraction of m g [-]
  double integral_limit = 20.0;  ///< |xi| cap [m s]
};

using LqrGain = Eigen::Matrix<double, 3, 13>;

/// The design: the discrete model, Q, R and the gain (allocates; call at set-up).
struct LqrDesign {
  Eigen::MatrixXd Ad, Bd, Q, R, P;
  LqrGain K = LqrGain::Zero();
  double spectral_radius = 0.0;  ///< of Ad - Bd K
  bool converged = false;
};
LqrDesign design_lqr(const SlungParams& model, const LqrWeights& weights, double control_period);

class LqrLaw final : public CopyableController<LqrLaw> {
 public:
  /// Designs the gain for the control period (allocates).
  LqrLaw(const SlungParams& model, const LqrWeights& weights, double control_period);
  void start(const ControllerInput& initial) override;
  ControlStatus step(const ControllerInput& input, double dt, ControllerOutput& output) override;
  const char* name() const override { return "lqr"; }
  void visit_state(StateVisitor& v) override { v("integral", xi_); }
  const LqrGain& gain() const { return K_; }

 private:
  SlungParams model_;
  LqrWeights weights_;
  LqrGain K_ = LqrGain::Zero();
  Vec3 xi_ = Vec3::Zero();
  Vec3 last_force_ = Vec3::Zero();
};

/// The registration of controller.type lqr and its fields controller.lqr.*.
ControllerPart lqr_part();

}  // namespace slung
