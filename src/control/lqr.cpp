#include "slung/control/lqr.hpp"

#include <cmath>

#include "baseline_common.hpp"
#include "slung/control/flight_controller.hpp"
#include "slung/core/math.hpp"
#include "slung/core/riccati.hpp"
#include "slung/model/linearization.hpp"

namespace slung {

LqrDesign design_lqr(const SlungParams& model, const LqrWeights& w, double T) {
  const HoverLinearization lin = hover_linearization(model);
  // augmented continuous model: [eta; nu; xi], xi' = p - r
  Eigen::MatrixXd A = Eigen::MatrixXd::Zero(13, 13);
  Eigen::MatrixXd B = Eigen::MatrixXd::Zero(13, 3);
  A.topLeftCorner(10, 10) = lin.A;
  A.block(10, 0, 3, 3).setIdentity();
  B.topRows(10) = lin.B;
  LqrDesign d;
  zoh_discretize(A, B, T, d.Ad, d.Bd);
  Eigen::VectorXd q(13);
  const double ip = 1.0 / (w.position * w.position), iv = 1.0 / (w.velocity * w.velocity);
  const double ia = 1.0 / std::pow(w.angle_deg * kDegToRad, 2);
  const double ir = 1.0 / std::pow(w.rate_deg * kDegToRad, 2);
  const double ii = 1.0 / (w.integral * w.integral);
  q << ip, ip, ip, ia, ia, iv, iv, iv, ir, ir, ii, ii, ii;
  d.Q = q.asDiagonal();
  const double fmax = w.force_fraction * model.total_mass() * model.gravity;
  d.R = Eigen::MatrixXd::Identity(3, 3) / (fmax * fmax);
  const RiccatiSolution s = solve_dare(d.Ad, d.Bd, d.Q, d.R);
  d.P = s.P;
  d.K = s.K;
  d.converged = s.converged;
  d.spectral_radius = spectral_radius(d.Ad - d.Bd * s.K);
  return d;
}

LqrLaw::LqrLaw(const SlungParams& model, const LqrWeights& weights, double control_period)
    : model_(model), weights_(weights) {
  const LqrDesign d = design_lqr(model, weights, control_period);
  if (d.converged) K_ = d.K;  // otherwise K = 0: the feed-forward alone (the run will show it)
  last_force_ = detail::hover_force(model_);
}

void LqrLaw::start(const ControllerInput&) {
  xi_.setZero();
  last_force_ = detail::hover_force(model_);
}

ControlStatus LqrLaw::step(const ControllerInput& in, double dt, ControllerOutput& out) {
  if (!detail::valid_time_step(dt))
    return detail::hold(out, last_force_, ControlStatus::kInvalidTimeStep);
  if (!detail::valid_input(in)) return detail::hold(out, last_force_, ControlStatus::kInvalidInput);
  const Vec3 e = in.eta.head<3>() - in.reference.r;
  Eigen::Matrix<double, 13, 1> x;
  x << e, in.eta.tail<2>(), in.nu.head<3>() - in.reference.dr, in.nu.tail<2>(), xi_;
  const Vec3 f = model_.total_mass() * (in.reference.ddr - model_.gravity * Vec3::UnitZ()) - K_ * x;
  if (!f.allFinite()) return detail::hold(out, last_force_, ControlStatus::kNumericalFailure);
  xi_ = saturate_norm(xi_ + dt * e, weights_.integral_limit);
  return detail::accept(in, f, K_.rightCols<3>() * xi_, last_force_, out);
}

namespace {
void lqr_fields(ParamFieldSink& f) {
  number_field<LqrWeights>(f, "lqr", "lqr.position", "m", positive_range(),
                           "Bryson's largest position error", &LqrWeights::position);
  number_field<LqrWeights>(f, "lqr", "lqr.velocity", "m/s", positive_range(),
                           "Bryson's largest velocity error", &LqrWeights::velocity);
  number_field<LqrWeights>(f, "lqr", "lqr.angle_deg", "deg", ParamRange{0.0, 90.0, true, false},
                           "Bryson's largest load angle", &LqrWeights::angle_deg);
  number_field<LqrWeights>(f, "lqr", "lqr.rate_deg", "deg/s", positive_range(),
                           "Bryson's largest load-angle rate", &LqrWeights::rate_deg);
  number_field<LqrWeights>(f, "lqr", "lqr.integral", "m s", positive_range(),
                           "Bryson's largest integral of the position error",
                           &LqrWeights::integral);
  number_field<LqrWeights>(
      f, "lqr", "lqr.force_fraction", "-", ParamRange{0.0, 10.0, true, false},
      "Bryson's largest force deviation from hover, as a fraction of (m_c + m_L) g",
      &LqrWeights::force_fraction);
  number_field<LqrWeights>(f, "lqr", "lqr.integral_limit", "m s", non_negative_range(),
                           "Cap on the integral of the position error (anti-windup)",
                           &LqrWeights::integral_limit);
}
}  // namespace

ControllerPart lqr_part() {
  return feedback_part("lqr", "LQR with integral action on the hover linearization", &lqr_fields,
                       [](const FlightControllerConfig& c) -> std::unique_ptr<Controller> {
                         return std::make_unique<LqrLaw>(c.model, c.params.value<LqrWeights>("lqr"),
                                                         c.control_period);
                       });
}

}  // namespace slung
