#pragma once
// The discrete algebraic Riccati equation of the infinite-horizon LQR,
//
//   P = A^T P A - A^T P B (R + B^T P B)^-1 B^T P A + Q,   K = (R + B^T P B)^-1 B^T P A,
//
// solved by the structure-preserving doubling algorithm (Chu, Fan, Lin 2005): with
// G = B R^-1 B^T, the iteration
//   A' = A (I + G H)^-1 A,  G' = G + A (I + G H)^-1 G A^T,  H' = H + A^T H (I + G H)^-1 A
// from (A, G, Q) converges quadratically to H = P for (A, B) stabilizable and (A, Q^1/2)
// detectable. For design at set-up (allocates); tests/validation/test_lqr.py checks it
// against SciPy's solve_discrete_are.

#include <Eigen/Dense>

namespace slung {

struct RiccatiSolution {
  Eigen::MatrixXd P;      ///< the stabilizing solution
  Eigen::MatrixXd K;      ///< the optimal gain: u = -K x
  double residual = 0.0;  ///< max |P - (A^T P A - ... + Q)| / max(1, max|P|)
  int iterations = 0;
  bool converged = false;  ///< residual below 1e-9 and the closed loop A - B K stable
};

/// Solve the DARE for A (n x n), B (n x m), Q (n x n, symmetric >= 0), R (m x m, > 0).
RiccatiSolution solve_dare(const Eigen::MatrixXd& A, const Eigen::MatrixXd& B,
                           const Eigen::MatrixXd& Q, const Eigen::MatrixXd& R);

/// Spectral radius of a square matrix (max |eigenvalue|).
double spectral_radius(const Eigen::MatrixXd& M);

}  // namespace slung
