#pragma once
// The Kane's-equations model of the UAV + pendulum load, paper eqs. (12)-(19).
//
//   M(eta) nu' + C(eta, nu) nu + G(eta) + D nu = tau + tau_a                         (12)
//
// eta = [p_N (3), phi_L, theta_L] (5x1), nu = d(eta)/dt (5x1). The cable direction is
// n = Rx(phi_L) Ry(theta_L) e3 = [s(th), -s(ph) c(th), c(ph) c(th)], the load at p + L n.
// tau = [F_N; 0; 0], tau_a = [w_N; 0; 0]. With epsilon > 0 the functions return the
// singularity-avoiding design model of eqs. (17)-(19); epsilon = 0 is the true model (13)-(14).

#include "slung/core/types.hpp"
#include "slung/model/params.hpp"

namespace slung {

/// M*(eta) of eq. (13); with epsilon > 0, M(eta) with M_44 of eq. (18). (5x5), symmetric.
Mat5 mass_matrix(const Vec5& eta, const SlungParams& params, double epsilon = 0.0);

/// C*(eta, nu) of eq. (14) (row 1 as corrected: docs/model.md, correction 1); with epsilon > 0,
/// C_44 of eq. (19).
Mat5 coriolis_matrix(const Vec5& eta, const Vec5& nu, const SlungParams& params,
                     double epsilon = 0.0);

/// G(eta) of eq. (15): the gradient of the potential energy.
Vec5 gravity_vector(const Vec5& eta, const SlungParams& params);

/// D = diag(0, 0, 0, d, d) of eq. (12).
Mat5 damping_matrix(const SlungParams& params);

/// Potential energy [J] (zero at p_z = 0, cable horizontal); G = dV/d(eta).
double potential_energy(const Vec5& eta, const SlungParams& params);

/// Kinetic energy [J] = 0.5 nu^T M*(eta) nu.
double kinetic_energy(const Vec5& eta, const Vec5& nu, const SlungParams& params);

/// nu' solved from eq. (12) (true model, epsilon = 0) for force F_N and wind w_N [N].
/// Singular at theta_L = +-pi/2; the simulator uses the regular unit-vector plant instead.
Vec5 forward_dynamics(const Vec5& eta, const Vec5& nu, const Vec3& force_N, const Vec3& wind_N,
                      const SlungParams& params);

/// One classical RK4 step of eq. (12) in its own coordinates [eta; nu] with the forces held
/// (for cross-checks against the plant; singular at theta_L = +-pi/2).
void eq12_rk4_step(Vec5& eta, Vec5& nu, const Vec3& force_N, const Vec3& wind_N,
                   const SlungParams& params, double dt);

}  // namespace slung
