#include "slung/model/linearization.hpp"

#include <unsupported/Eigen/MatrixFunctions>

#include "slung/model/kane.hpp"

namespace slung {

HoverLinearization hover_linearization(const SlungParams& params) {
  const Vec3 hover(0.0, 0.0, -params.total_mass() * params.gravity);
  const Vec5 eta0 = Vec5::Zero();
  const Vec5 nu0 = Vec5::Zero();
  HoverLinearization lin;
  lin.A.setZero();
  lin.B.setZero();
  lin.A.topRightCorner<5, 5>().setIdentity();  // eta' = nu
  const double h = 1e-6;
  for (int j = 0; j < 10; ++j) {
    Vec5 ep = eta0, em = eta0, np = nu0, nm = nu0;
    if (j < 5) {
      ep(j) += h;
      em(j) -= h;
    } else {
      np(j - 5) += h;
      nm(j - 5) -= h;
    }
    const Vec5 d = (forward_dynamics(ep, np, hover, Vec3::Zero(), params) -
                    forward_dynamics(em, nm, hover, Vec3::Zero(), params)) /
                   (2.0 * h);
    lin.A.block<5, 1>(5, j) = d;
  }
  for (int j = 0; j < 3; ++j) {
    Vec3 fp = hover, fm = hover;
    fp(j) += h;
    fm(j) -= h;
    lin.B.block<5, 1>(5, j) = (forward_dynamics(eta0, nu0, fp, Vec3::Zero(), params) -
                               forward_dynamics(eta0, nu0, fm, Vec3::Zero(), params)) /
                              (2.0 * h);
  }
  return lin;
}

void zoh_discretize(const Eigen::MatrixXd& A, const Eigen::MatrixXd& B, double T,
                    Eigen::MatrixXd& Ad, Eigen::MatrixXd& Bd) {
  const Eigen::Index n = A.rows(), m = B.cols();
  Eigen::MatrixXd M = Eigen::MatrixXd::Zero(n + m, n + m);
  M.topLeftCorner(n, n) = A * T;
  M.topRightCorner(n, m) = B * T;
  const Eigen::MatrixXd E = M.exp();
  Ad = E.topLeftCorner(n, n);
  Bd = E.topRightCorner(n, m);
}

}  // namespace slung
