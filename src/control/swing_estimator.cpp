#include "slung/control/swing_estimator.hpp"

#include <cmath>

#include "slung/model/attitude.hpp"

namespace slung {
namespace {

// n_z of a state, kept away from 0 (the estimator is for loads below the UAV)
double nz_of(const Vec6& x) {
  const double h2 = x(0) * x(0) + x(1) * x(1);
  return std::sqrt(std::max(1.0 - h2, 1e-4));
}

Vec3 direction(const Vec6& x) { return Vec3(x(0), x(1), nz_of(x)); }

// dn/dt: the horizontal rates and the vertical one that keeps |n| = 1
Vec3 direction_rate(const Vec6& x) {
  const double nz = nz_of(x);
  return Vec3(x(2), x(3), -(x(0) * x(2) + x(1) * x(3)) / nz);
}

}  // namespace

SwingEstimator::SwingEstimator(const SwingEstimatorParams& params) : p_(params) { reset(); }

void SwingEstimator::reset(const LoadAngles& a) {
  const Vec3 n(std::sin(a.theta), -std::sin(a.phi) * std::cos(a.theta),
               std::cos(a.phi) * std::cos(a.theta));
  x_ = Vec6::Zero();
  x_(0) = n.x();
  x_(1) = n.y();
  P_ = Mat6::Zero();
  const double sa = p_.initial_angle, sr = p_.initial_rate, sb = p_.initial_bias;
  P_.diagonal() << sa * sa, sa * sa, sr * sr, sr * sr, sb * sb, sb * sb;
  skipped_ = 0;
}

// d/dt (n_h, u, b): the pendulum under the measured effective gravity s; b a random walk
Vec6 SwingEstimator::derivative(const Vec6& x, const Vec3& s) const {
  const Vec3 n = direction(x), nd = direction_rate(x);
  const Vec3 ndd = (s - n * n.dot(s)) / p_.load_length - nd.squaredNorm() * n;
  Vec6 d;
  d << x(2), x(3), ndd.x(), ndd.y(), 0.0, 0.0;
  return d;
}

// the accelerometer's body x and y: the cable's pull and the disturbance, not the thrust
Vec2 SwingEstimator::measurement(const Vec6& x, const Vec3& s, const Mat3& R_NB) const {
  const Vec3 n = direction(x), nd = direction_rate(x);
  const double tension = p_.load_mass * (n.dot(s) + p_.load_length * nd.squaredNorm());
  const Vec3 f_N = tension * n / p_.vehicle_mass + Vec3(x(4), x(5), 0.0);
  return (R_NB.transpose() * f_N).head<2>();
}

void SwingEstimator::update(const Vec3& f_B, const Vec3& rpy, double dt) {
  if (!f_B.allFinite() || !rpy.allFinite() || !(dt > 0.0) || dt > 1.0) {
    ++skipped_;
    return;
  }
  const Mat3 R_NB = quaternion_zyx(rpy.x(), rpy.y(), rpy.z()).toRotationMatrix();
  const Vec3 s = -(R_NB * f_B);  // g e_z - a_p: the effective gravity at the suspension point

  // predict: RK4 of the mean, the Jacobian by central differences, F = I + A dt
  auto rk4 = [&](const Vec6& x0) {
    const Vec6 k1 = derivative(x0, s);
    const Vec6 k2 = derivative(x0 + 0.5 * dt * k1, s);
    const Vec6 k3 = derivative(x0 + 0.5 * dt * k2, s);
    const Vec6 k4 = derivative(x0 + dt * k3, s);
    return Vec6(x0 + dt / 6.0 * (k1 + 2.0 * k2 + 2.0 * k3 + k4));
  };
  Mat6 F;
  for (int j = 0; j < 6; ++j) {
    const double h = 1e-6;
    Vec6 xp = x_, xm = x_;
    xp(j) += h;
    xm(j) -= h;
    F.col(j) = (rk4(xp) - rk4(xm)) / (2.0 * h);
  }
  Vec6 x = rk4(x_);
  Mat6 Q = Mat6::Zero();
  // white acceleration on u (and the accelerometer's noise through s / L), a walk on b
  const double qu =
      p_.swing_noise * p_.swing_noise + std::pow(p_.accel_noise / p_.load_length, 2.0) * dt;
  Q(2, 2) = Q(3, 3) = qu * dt;
  Q(0, 0) = Q(1, 1) = qu * dt * dt * dt / 3.0;
  Q(0, 2) = Q(2, 0) = Q(1, 3) = Q(3, 1) = qu * dt * dt / 2.0;
  Q(4, 4) = Q(5, 5) = p_.bias_walk * p_.bias_walk * dt;
  Mat6 P = F * P_ * F.transpose() + Q;

  // correct with the accelerometer's body x and y
  const Vec2 z = f_B.head<2>();
  Eigen::Matrix<double, 2, 6> H;
  for (int j = 0; j < 6; ++j) {
    const double h = 1e-6;
    Vec6 xp = x, xm = x;
    xp(j) += h;
    xm(j) -= h;
    H.col(j) = (measurement(xp, s, R_NB) - measurement(xm, s, R_NB)) / (2.0 * h);
  }
  const Mat2 Rm = Mat2::Identity() * (p_.accel_noise * p_.accel_noise);
  const Mat2 S = H * P * H.transpose() + Rm;
  const double det = S.determinant();
  if (std::isfinite(det) && det > 1e-300) {
    const Eigen::Matrix<double, 6, 2> K = P * H.transpose() * S.inverse();
    const Vec6 xc = x + K * (z - measurement(x, s, R_NB));
    // Joseph form: P stays symmetric positive semi-definite
    const Mat6 IKH = Mat6::Identity() - K * H;
    const Mat6 Pc = IKH * P * IKH.transpose() + K * Rm * K.transpose();
    if (xc.allFinite() && Pc.allFinite() && xc.head<2>().squaredNorm() < 0.99) {
      x = xc;
      P = 0.5 * (Pc + Pc.transpose());
    } else {
      ++skipped_;
    }
  } else {
    ++skipped_;
  }
  if (x.allFinite() && P.allFinite() && x.head<2>().squaredNorm() < 0.99) {
    x_ = x;
    P_ = P;
  } else {
    ++skipped_;  // held: the last estimate stands
  }
}

LoadAngles SwingEstimator::angles() const {
  const Vec3 n = direction(x_), nd = direction_rate(x_);
  // n = (sin th, -sin ph cos th, cos ph cos th)
  const double theta = std::asin(std::clamp(n.x(), -1.0, 1.0));
  const double phi = std::atan2(-n.y(), n.z());
  const double ct = std::cos(theta), cp = std::cos(phi), sp = std::sin(phi);
  const double theta_dot = nd.x() / ct;
  // dn_y/dt = -cos ph cos th phi_dot + sin ph sin th theta_dot
  const double phi_dot = (sp * std::sin(theta) * theta_dot - nd.y()) / (cp * ct);
  return LoadAngles{phi, theta, phi_dot, theta_dot};
}

Vec2 SwingEstimator::angle_sigma() const {
  // to first order at small angles: theta ~ n_x, phi ~ -n_y / n_z
  const double nz = nz_of(x_);
  return Vec2(std::sqrt(std::max(P_(1, 1), 0.0)) / nz, std::sqrt(std::max(P_(0, 0), 0.0)));
}

}  // namespace slung
