#include "slung/model/kane.hpp"

#include <Eigen/LU>
#include <cmath>

#include "slung/core/rk4.hpp"

namespace slung {

Mat5 mass_matrix(const Vec5& eta, const SlungParams& params, double epsilon) {
  const double mt = params.total_mass();
  const double mL = params.load.mass;
  const double L = params.load.length;
  const double sph = std::sin(eta(3)), cph = std::cos(eta(3));
  const double sth = std::sin(eta(4)), cth = std::cos(eta(4));

  // eq. (13)
  Mat5 M = Mat5::Zero();
  M(0, 0) = M(1, 1) = M(2, 2) = mt;
  M(0, 4) = M(4, 0) = L * mL * cth;
  M(1, 3) = M(3, 1) = -L * mL * cph * cth;
  M(1, 4) = M(4, 1) = L * mL * sph * sth;
  M(2, 3) = M(3, 2) = -L * mL * cth * sph;
  M(2, 4) = M(4, 2) = -L * mL * cph * sth;
  M(3, 3) = L * L * mL * cth * cth + epsilon * sth * sth;  // eq. (18) when epsilon > 0
  M(4, 4) = L * L * mL;
  return M;
}

Mat5 coriolis_matrix(const Vec5& eta, const Vec5& nu, const SlungParams& params, double epsilon) {
  const double mL = params.load.mass;
  const double L = params.load.length;
  const double sph = std::sin(eta(3)), cph = std::cos(eta(3));
  const double sth = std::sin(eta(4)), cth = std::cos(eta(4));
  const double s2th = std::sin(2.0 * eta(4));
  const double dph = nu(3), dth = nu(4);

  // eq. (14), row 1 as corrected (docs/model.md, correction 1); columns 1-3 are zero
  Mat5 C = Mat5::Zero();
  C(0, 4) = -L * mL * sth * dth;
  C(1, 3) = L * mL * (dph * cth * sph + dth * cph * sth);
  C(1, 4) = L * mL * (dph * cph * sth + dth * cth * sph);
  C(2, 3) = -L * mL * (dph * cph * cth - dth * sph * sth);
  C(2, 4) = -L * mL * (dth * cph * cth - dph * sph * sth);
  C(3, 3) = -0.5 * L * L * mL * dth * s2th + 0.5 * epsilon * dth * s2th;  // eq. (19)
  C(3, 4) = -0.5 * L * L * mL * dph * s2th;
  C(4, 3) = 0.5 * L * L * mL * dph * s2th;
  return C;
}

Vec5 gravity_vector(const Vec5& eta, const SlungParams& params) {
  const double mL = params.load.mass;
  const double L = params.load.length;
  const double g = params.gravity;
  const double sph = std::sin(eta(3)), cph = std::cos(eta(3));
  const double sth = std::sin(eta(4)), cth = std::cos(eta(4));
  // eq. (15)
  Vec5 G;
  G << 0.0, 0.0, -g * params.total_mass(), L * g * mL * cth * sph, L * g * mL * cph * sth;
  return G;
}

Mat5 damping_matrix(const SlungParams& params) {
  Mat5 D = Mat5::Zero();
  D(3, 3) = D(4, 4) = params.load.damping;
  return D;
}

double potential_energy(const Vec5& eta, const SlungParams& params) {
  const double g = params.gravity;
  const double n_z = std::cos(eta(3)) * std::cos(eta(4));
  // NED: height is -z, so V = -m g z
  return -params.total_mass() * g * eta(2) - params.load.mass * g * params.load.length * n_z;
}

double kinetic_energy(const Vec5& eta, const Vec5& nu, const SlungParams& params) {
  return 0.5 * nu.dot(mass_matrix(eta, params) * nu);
}

Vec5 forward_dynamics(const Vec5& eta, const Vec5& nu, const Vec3& force_N, const Vec3& wind_N,
                      const SlungParams& params) {
  Mat5 D = damping_matrix(params);
  if (params.load.damping_model == SwingDampingModel::kIsotropic) {
    const double cth = std::cos(eta(4));
    D(3, 3) *= cth * cth;
  }
  Vec5 tau = Vec5::Zero();
  tau.head<3>() = force_N + wind_N;
  const Vec5 rhs =
      tau - coriolis_matrix(eta, nu, params) * nu - gravity_vector(eta, params) - D * nu;
  return mass_matrix(eta, params).partialPivLu().solve(rhs);
}

void eq12_rk4_step(Vec5& eta, Vec5& nu, const Vec3& F, const Vec3& w, const SlungParams& p,
                   double h) {
  // state [eta, nu] as the columns of a 5x2 matrix, derivative [nu, nu'] by eq. (12)
  using State = Eigen::Matrix<double, 5, 2>;
  const auto f = [&](const State& x) {
    State d;
    d << x.col(1), forward_dynamics(x.col(0), x.col(1), F, w, p);
    return d;
  };
  State x;
  x << eta, nu;
  x = rk4_step(x, h, f);
  eta = x.col(0);
  nu = x.col(1);
}

}  // namespace slung
