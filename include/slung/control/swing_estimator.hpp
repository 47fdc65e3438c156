#pragma once
// The load's swing from the UAV's own measurements, without a payload sensor: an extended
// Kalman filter on the cable direction, driven and corrected by the autopilot's IMU.
//
// State x = (n_x, n_y, u_x, u_y, b_x, b_y): the horizontal components of the cable's unit
// vector n (UAV to load, NED), their rates u = d(n_h)/dt, and a slowly varying disturbance
// b (the wind's force on the UAV per unit mass and the accelerometer's bias, NED
// horizontal, m/s^2).
//
// Process (the pendulum of eqs. (12)-(19) under a moving suspension point, point mass on a
// rigid cable): with s = g e_z - a_p = -f_N the measured specific force turned into NED
// (f_N = R_NB f_B),  d2n/dt2 = (1/L) (I - n n^T) s - |dn/dt|^2 n,  n_z = sqrt(1 - |n_h|^2).
// Measurement: the accelerometer's body x and y axes read the cable's pull and the wind
// but not the thrust (along body z):  z = [R_NB^T (T n / m_c + b)]_{x,y},  with the
// tension T = m_L (n . s + L |dn/dt|^2). docs/estimation.md has the derivation and what
// can and cannot be observed.
//
// A step never allocates, never throws, and never returns a non-finite estimate: an input
// that is not finite is skipped (the estimate predicted on), a state that would leave the
// unit disc is held.

#include "slung/control/measurement.hpp"
#include "slung/core/types.hpp"

namespace slung {

struct SwingEstimatorParams {
  double load_length = 4.2;   ///< L the estimator believes [m]
  double load_mass = 0.25;    ///< m_L [kg]
  double vehicle_mass = 2.5;  ///< m_c [kg]
  double gravity = 9.81;      ///< [m/s^2]
  double accel_noise = 0.05;  ///< 1-sigma of the accelerometer per sample [m/s^2] (R)
  double swing_noise = 0.05;  ///< process noise on d(u)/dt [1/s^2 / sqrt(Hz)] (unmodelled)
  /// random walk of b [m/s^2 / sqrt(s)]: gusts move the UAV's drag this fast (Dryden W20 =
  /// 5 m/s on 0.1 m^2 of drag area; docs/estimation.md)
  double bias_walk = 0.15;
  double initial_angle = 0.02;  ///< 1-sigma of the initial n_h [-] (about 1 deg: at rest, hanging)
  double initial_rate = 0.05;   ///< 1-sigma of the initial u [1/s]
  double initial_bias = 2.0;  ///< 1-sigma of the initial b [m/s^2] (a wind force of 5 N on 2.5 kg)
};

using Vec6 = Eigen::Matrix<double, 6, 1>;
using Mat6 = Eigen::Matrix<double, 6, 6>;

class SwingEstimator {
 public:
  explicit SwingEstimator(const SwingEstimatorParams& params);
  /// Start hanging straight and still (or at the given angles), with the initial spread.
  void reset(const LoadAngles& initial = {});
  /// One step of dt [s] with the IMU's specific force and the attitude (roll, pitch, yaw)
  /// it is resolved in: predict, then correct with its body x/y axes.
  void update(const Vec3& specific_force_B, const Vec3& attitude_rpy, double dt);

  /// phi_L, theta_L and their rates from the estimate.
  LoadAngles angles() const;
  const Vec6& state() const { return x_; }
  const Mat6& covariance() const { return P_; }
  /// 1-sigma of phi_L and theta_L [rad] (from P, to first order).
  Vec2 angle_sigma() const;
  /// Steps whose input was not finite (skipped), and corrections not applied (an
  /// ill-conditioned innovation).
  std::size_t skipped() const { return skipped_; }

 private:
  Vec6 derivative(const Vec6& x, const Vec3& s) const;
  Vec2 measurement(const Vec6& x, const Vec3& s, const Mat3& R_NB) const;
  SwingEstimatorParams p_;
  Vec6 x_ = Vec6::Zero();
  Mat6 P_ = Mat6::Identity();
  std::size_t skipped_ = 0;
};

}  // namespace slung
