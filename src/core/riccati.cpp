#include "slung/core/riccati.hpp"

#include <Eigen/Eigenvalues>
#include <algorithm>
#include <cmath>

namespace slung {

double spectral_radius(const Eigen::MatrixXd& M) {
  if (M.size() == 0) return 0.0;
  const Eigen::EigenSolver<Eigen::MatrixXd> es(M, false);
  return es.eigenvalues().cwiseAbs().maxCoeff();
}

RiccatiSolution solve_dare(const Eigen::MatrixXd& A, const Eigen::MatrixXd& B,
                           const Eigen::MatrixXd& Q, const Eigen::MatrixXd& R) {
  const Eigen::Index n = A.rows();
  const Eigen::MatrixXd I = Eigen::MatrixXd::Identity(n, n);
  Eigen::MatrixXd Ak = A;
  Eigen::MatrixXd Gk = B * R.ldlt().solve(B.transpose());
  Eigen::MatrixXd Hk = 0.5 * (Q + Q.transpose());
  RiccatiSolution s;
  for (s.iterations = 1; s.iterations <= 100; ++s.iterations) {
    const Eigen::PartialPivLU<Eigen::MatrixXd> W(I + Gk * Hk);
    const Eigen::MatrixXd WA = W.solve(Ak);
    const Eigen::MatrixXd WG = W.solve(Gk);
    const Eigen::MatrixXd H_next = Hk + Ak.transpose() * Hk * WA;
    const Eigen::MatrixXd G_next = Gk + Ak * WG * Ak.transpose();
    Ak = Ak * WA;
    const double change = (H_next - Hk).cwiseAbs().maxCoeff();
    Hk = 0.5 * (H_next + H_next.transpose());
    Gk = 0.5 * (G_next + G_next.transpose());
    if (!Hk.allFinite()) break;
    if (change <= 1e-14 * std::max(1.0, Hk.cwiseAbs().maxCoeff())) break;
  }
  s.P = Hk;
  const Eigen::MatrixXd S = R + B.transpose() * s.P * B;
  s.K = S.ldlt().solve(B.transpose() * s.P * A);
  const Eigen::MatrixXd rhs = A.transpose() * s.P * A -
                              A.transpose() * s.P * B * S.ldlt().solve(B.transpose() * s.P * A) + Q;
  s.residual = (s.P - rhs).cwiseAbs().maxCoeff() / std::max(1.0, s.P.cwiseAbs().maxCoeff());
  s.converged =
      s.P.allFinite() && s.K.allFinite() && s.residual < 1e-9 && spectral_radius(A - B * s.K) < 1.0;
  return s;
}

}  // namespace slung
