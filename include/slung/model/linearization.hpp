#pragma once
// The model of eqs. (12)-(19) linearized about hover (eta = [p0, 0, 0], nu = 0, F = -(m_c +
// m_L) g e3): x = [eta - eta0; nu] (10 states), u = F - F_hover (3 inputs),
//   x' = A x + B u.
// Central differences of forward_dynamics(); tests/unit/baseline_test.cpp checks them
// against the analytic small-angle model (for d = 0: m_c x'' = F_x + m_L g theta_L,
// m_c L theta_L'' = -(m_c + m_L) g theta_L - F_x, and the mirror image in y and phi_L).

#include <Eigen/Core>

#include "slung/model/params.hpp"

namespace slung {

struct HoverLinearization {
  Eigen::Matrix<double, 10, 10> A;
  Eigen::Matrix<double, 10, 3> B;
};

HoverLinearization hover_linearization(const SlungParams& params);

/// The zero-order-hold discretization of x' = A x + B u over a period T [s]: x_{k+1} =
/// Ad x_k + Bd u_k with [Ad Bd; 0 I] = exp([A B; 0 0] T) (allocates; for design).
void zoh_discretize(const Eigen::MatrixXd& A, const Eigen::MatrixXd& B, double T,
                    Eigen::MatrixXd& Ad, Eigen::MatrixXd& Bd);

}  // namespace slung
