#include "slung/control/backstepping.hpp"

#include <cmath>

#include "slung/control/flight_controller.hpp"
#include "slung/model/kane.hpp"

namespace slung {

const char* to_string(ControlStatus status) {
  switch (status) {
    case ControlStatus::kOk:
      return "ok";
    case ControlStatus::kForceLimited:
      return "force_limited";
    case ControlStatus::kInvalidInput:
      return "invalid_input";
    case ControlStatus::kInvalidTimeStep:
      return "invalid_time_step";
    case ControlStatus::kNumericalFailure:
      return "numerical_failure";
  }
  return "unknown";
}

BacksteppingController::BacksteppingController(const SlungParams& model,
                                               const BacksteppingGains& gains)
    : model_(model), gains_(gains) {
  reset();
}

void BacksteppingController::reset(const Vec3& wind_estimate_N, const Vec2& alpha45) {
  w_hat_ = wind_estimate_N.allFinite() ? wind_estimate_N : Vec3::Zero();
  alpha45_ = alpha45.allFinite() ? alpha45 : Vec2::Zero();
  // hover force until the first valid update
  last_force_ = Vec3(0.0, 0.0, -model_.total_mass() * model_.gravity);
}

namespace {

bool solve2(const Mat2& A, const Vec2& b, Vec2& x) {
  const double det = A(0, 0) * A(1, 1) - A(0, 1) * A(1, 0);
  const double scale = A.cwiseAbs().maxCoeff();
  if (!std::isfinite(det) || !(std::abs(det) > 1e-12 * scale * scale)) return false;
  x << (A(1, 1) * b(0) - A(0, 1) * b(1)) / det, (A(0, 0) * b(1) - A(1, 0) * b(0)) / det;
  return x.allFinite();
}

}  // namespace

ControlStatus BacksteppingController::update(const ControllerInput& in, double dt,
                                             ControllerOutput& out) {
  auto hold = [&](ControlStatus status) {
    out.force_N = last_force_;
    out.wind_estimate_N = w_hat_;
    out.alpha45 = alpha45_;
    out.status = status;
    return status;
  };
  if (!std::isfinite(dt) || !(dt > 0.0) || dt > 1.0) return hold(ControlStatus::kInvalidTimeStep);
  if (!in.eta.allFinite() || !in.nu.allFinite() || !in.reference.r.allFinite() ||
      !in.reference.dr.allFinite() || !in.reference.ddr.allFinite())
    return hold(ControlStatus::kInvalidInput);

  const Mat3& K1 = gains_.K1;
  const Mat5& K2 = gains_.K2;
  const double eps = gains_.epsilon;

  // errors and the first stabilizing functions, eqs. (20), (21), (27)
  const Vec3 z1 = in.eta.head<3>() - in.reference.r;
  Vec5 alpha;
  alpha << in.reference.dr - K1 * z1, alpha45_;
  const Vec5 z2 = in.nu - alpha;
  const Vec3 alpha13_dot = in.reference.ddr - K1 * z2.head<3>() + K1 * (K1 * z1);  // (39)

  // design model, eqs. (17)-(19)
  const Mat5 M = mass_matrix(in.eta, model_, eps);
  const Mat5 C = coriolis_matrix(in.eta, in.nu, model_, eps);
  const Vec5 G = gravity_vector(in.eta, model_);
  const double d = model_.load.damping;

  // alpha_4:5 dynamics (38)/(42): M_a a' = -(D_a + C_a + K2_45,45) a + b, b from gamma
  const Mat2 Ma = M.block<2, 2>(3, 3);
  const Mat2 Ca = C.block<2, 2>(3, 3);
  const Mat2 K2aa = K2.block<2, 2>(3, 3);
  const Vec2 b = -G.tail<2>() + K2.block<2, 3>(3, 0) * z2.head<3>() + K2aa * in.nu.tail<2>() -
                 M.block<2, 3>(3, 0) * alpha13_dot;
  Mat2 A = d * Mat2::Identity() + Ca + K2aa;
  // backward Euler on the linear part: (M_a + dt A) a' = b - A a
  Vec2 alpha45_dot;
  if (!solve2(Ma + dt * A, b - A * alpha45_, alpha45_dot)) {
    // C_a can make the implicit matrix indefinite at large rates: keep it explicit then
    A = d * Mat2::Identity() + K2aa;
    const Vec2 rhs = b - A * alpha45_ - Ca * alpha45_;
    if (!solve2(Ma + dt * A, rhs, alpha45_dot)) return hold(ControlStatus::kNumericalFailure);
  }

  // the force, eq. (40) (-z1 is -H^T z1, unscaled)
  Vec3 F = C.block<3, 2>(0, 3) * alpha45_ + G.head<3>() - z1 + M.block<3, 3>(0, 0) * alpha13_dot +
           M.block<3, 2>(0, 3) * alpha45_dot - (K2 * z2).head<3>() - w_hat_;
  const Vec3 w_hat_next = w_hat_ + dt * gains_.rho * z2.head<3>();  // (32)
  const Vec2 alpha45_next = alpha45_ + dt * alpha45_dot;
  if (!F.allFinite() || !w_hat_next.allFinite() || !alpha45_next.allFinite())
    return hold(ControlStatus::kNumericalFailure);

  ControlStatus status = ControlStatus::kOk;
  const double norm = F.stableNorm();
  if (norm > gains_.force_limit) {
    F *= gains_.force_limit / norm;
    status = ControlStatus::kForceLimited;
  }

  w_hat_ = w_hat_next;
  alpha45_ = alpha45_next;
  last_force_ = F;
  out.force_N = F;
  out.wind_estimate_N = w_hat_;
  out.alpha45 = alpha45_;
  out.position_error = z1;
  out.velocity_error = z2;
  out.status = status;
  return status;
}

ControllerPart backstepping_part() {
  return feedback_part("backstepping", "Theorem 1", nullptr,
                       [](const FlightControllerConfig& c) -> std::unique_ptr<Controller> {
                         return std::make_unique<BacksteppingLaw>(c.model, c.gains);
                       });
}

}  // namespace slung
