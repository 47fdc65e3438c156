#include "slung/estimation/swing_estimator.hpp"

#include <algorithm>
#include <cmath>
#include <numbers>
#include <stdexcept>
#include <string>

#include "slung/core/rk4.hpp"
#include "slung/model/attitude.hpp"

namespace slung {
namespace {

using Jacobian2 = Eigen::Matrix<double, 2, kSwingStates>;

// n_z of a state, kept away from 0 (the estimator is for loads below the UAV)
double nz_of(const SwingState& x) {
  const double h2 = x(0) * x(0) + x(1) * x(1);
  return std::sqrt(std::max(1.0 - h2, 1e-4));
}

Vec3 direction(const SwingState& x) { return Vec3(x(0), x(1), nz_of(x)); }

// dn/dt: the horizontal rates and the vertical one that keeps |n| = 1
Vec3 direction_rate(const SwingState& x) {
  const double nz = nz_of(x);
  return Vec3(x(2), x(3), -(x(0) * x(2) + x(1) * x(3)) / nz);
}

// the Jacobian of f at x by central differences (steps relative to the state's size)
template <int Rows, typename F>
Eigen::Matrix<double, Rows, kSwingStates> central_jacobian(const F& f, const SwingState& x) {
  Eigen::Matrix<double, Rows, kSwingStates> J;
  for (int j = 0; j < kSwingStates; ++j) {
    const double h = 1e-6 * std::max(1.0, std::abs(x(j)));
    SwingState xp = x, xm = x;
    xp(j) += h;
    xm(j) -= h;
    J.col(j) = (f(xp) - f(xm)) / (2.0 * h);
  }
  return J;
}

}  // namespace

VerticalBiasEstimator::VerticalBiasEstimator(double velocity_noise, double bias_walk,
                                             double initial_bias)
    : r_(velocity_noise * velocity_noise), q_(bias_walk * bias_walk), initial_(initial_bias) {
  reset();
}

void VerticalBiasEstimator::reset(double v_z) {
  x_ << v_z, 0.0;
  P_ << r_, 0.0, 0.0, initial_ * initial_;
  started_ = false;
}

void VerticalBiasEstimator::update(double f_Nz, double v_z, double gravity, double dt) {
  if (!std::isfinite(f_Nz) || !std::isfinite(v_z) || !std::isfinite(gravity) || !(dt > 0.0) ||
      dt > 1.0)
    return;
  if (!started_) {  // the first velocity starts the channel
    x_(0) = v_z;
    started_ = true;
    return;
  }
  // predict: v_z += (f_Nz + g - b) dt; F = [1 -dt; 0 1]
  x_(0) += (f_Nz + gravity - x_(1)) * dt;
  Mat2 F;
  F << 1.0, -dt, 0.0, 1.0;
  Mat2 P = F * P_ * F.transpose();
  P(1, 1) += q_ * dt;
  // correct with the measured v_z
  const double s = P(0, 0) + r_;
  if (!(s > 0.0)) return;
  const Vec2 k = P.col(0) / s;
  const double y = v_z - x_(0);
  const Vec2 x = x_ + k * y;
  Mat2 Pc = P - k * P.row(0);
  Pc = 0.5 * (Pc + Pc.transpose());
  if (x.allFinite() && Pc.allFinite() && std::abs(x(1)) < 5.0) {
    x_ = x;
    P_ = Pc;
  }
}

void SwingEstimator::set_vertical_bias(double bias, double sigma) {
  if (std::isfinite(bias) && std::isfinite(sigma) && sigma >= 0.0) {
    vertical_bias_ = bias;
    vertical_bias_sigma_ = sigma;
  }
}

SwingEstimator::SwingEstimator(const SwingEstimatorParams& params) : p_(params) {
  const std::string bad = check(p_);
  if (!bad.empty()) throw std::invalid_argument("SwingEstimator: " + bad);
  reset();
}

std::string check(const SwingEstimatorParams& p) {
  // the model the filter flies on: a positive, finite cable, masses, gravity and noise
  const auto positive = [](double v) { return v > 0.0 && std::isfinite(v); };
  const auto text = [](const char* name, double v) {
    return std::string(name) + " = " + std::to_string(v) + " must be positive and finite";
  };
  if (!positive(p.load_length)) return text("load_length", p.load_length);
  if (!positive(p.load_mass)) return text("load_mass", p.load_mass);
  if (!positive(p.vehicle_mass)) return text("vehicle_mass", p.vehicle_mass);
  if (!positive(p.gravity)) return text("gravity", p.gravity);
  if (!positive(p.accel_noise)) return text("accel_noise", p.accel_noise);
  if (!positive(p.adaptive_time)) return text("adaptive_time", p.adaptive_time);
  if (!positive(p.air_density)) return text("air_density", p.air_density);
  return {};
}

void SwingEstimator::reset(const LoadAngles& a) {
  const Vec3 n(std::sin(a.theta), -std::sin(a.phi) * std::cos(a.theta),
               std::cos(a.phi) * std::cos(a.theta));
  x_ = SwingState::Zero();
  x_(0) = n.x();
  x_(1) = n.y();
  x_(6) = p_.load_length;
  x_(7) = p_.load_mass / p_.vehicle_mass;
  P_ = SwingCovariance::Zero();
  const double sa = p_.initial_angle, sr = p_.initial_rate, sb = p_.initial_bias;
  const double sl = p_.identify ? p_.initial_length_spread * x_(6) : 0.0;
  const double sm = p_.identify ? p_.initial_mass_spread * x_(7) : 0.0;
  P_.diagonal() << sa * sa, sa * sa, sr * sr, sr * sr, sb * sb, sb * sb, sl * sl, sm * sm;
  skipped_ = 0;
  projected_ = 0;
  restarts_ = 0;
  quasi_static_restarts_ = 0;
  have_s_mean_ = false;
  inconsistent_time_ = 0.0;
  velocity_known_ = false;
  velocity_change_.setZero();
  noise_var_ = p_.accel_noise * p_.accel_noise;
}

void SwingEstimator::set_velocity(const Vec3& v_N) {
  if (!v_N.allFinite()) {
    velocity_known_ = false;
    velocity_change_.setZero();
    return;
  }
  // accumulated until a prediction applies it (a step without an IMU sample predicts none)
  if (velocity_known_)
    velocity_change_ += Vec3(v_N.x() - velocity_.x(), v_N.y() - velocity_.y(), 0.0);
  velocity_ = v_N;
  velocity_known_ = true;
}

void SwingEstimator::set_model(double length, double load_mass) {
  if (!std::isfinite(length) || !(length > 0.0) || !std::isfinite(load_mass) || !(load_mass >= 0.0))
    return;
  x_(6) = length;
  x_(7) = load_mass / p_.vehicle_mass;
  P_.row(6).setZero();
  P_.col(6).setZero();
  P_.row(7).setZero();
  P_.col(7).setZero();
}

// d/dt (n_h, u, b, L, mu): the pendulum of length L under the measured effective gravity s;
// b, L and mu random walks
Vec3 SwingEstimator::effective_gravity(const SwingState& x, const Vec3& s) const {
  if (!(p_.drag_area > 0.0) || !(p_.load_drag_area > 0.0) || !(x(7) > 0.0)) return s;
  // the air relative to the UAV from its drag F_U = m_c b = k_U |a| a (horizontal), with
  // |F_U| smoothed near 0 so that the Jacobian stays finite
  const double k_u = 0.5 * p_.air_density * p_.drag_area;
  const double k_l = 0.5 * p_.air_density * p_.load_drag_area;
  const Vec3 f_u(p_.vehicle_mass * x(4), p_.vehicle_mass * x(5), 0.0);
  const double magnitude = std::sqrt(f_u.squaredNorm() + 1e-6);
  const Vec3 air_rel_uav = f_u / std::sqrt(k_u * magnitude);
  // the load moves with the UAV plus L n'
  const Vec3 air_rel_load = air_rel_uav - x(6) * direction_rate(x);
  const Vec3 drag = k_l * air_rel_load.norm() * air_rel_load;
  return s + drag / (x(7) * p_.vehicle_mass);
}

SwingState SwingEstimator::derivative(const SwingState& x, const Vec3& s_measured) const {
  const Vec3 s = effective_gravity(x, s_measured);
  const Vec3 n = direction(x), nd = direction_rate(x);
  const Vec3 ndd = (s - n * n.dot(s)) / x(6) - nd.squaredNorm() * n;
  SwingState d = SwingState::Zero();
  d(0) = x(2);
  d(1) = x(3);
  d(2) = ndd.x();
  d(3) = ndd.y();
  return d;
}

// the accelerometer: the cable's pull T n / m_c and the disturbance, without the thrust
// (which only body z reads)
Vec3 SwingEstimator::measurement(const SwingState& x, const Vec3& s_measured,
                                 const Mat3& R_NB) const {
  const Vec3 s = effective_gravity(x, s_measured);
  const Vec3 n = direction(x), nd = direction_rate(x);
  const double pull = x(7) * (n.dot(s) + x(6) * nd.squaredNorm());  // T / m_c
  const Vec3 f_N = pull * n + Vec3(x(4), x(5), 0.0);
  return R_NB.transpose() * f_N;
}

bool SwingEstimator::admissible(const SwingState& x) const {
  return x.allFinite() && x.head<2>().squaredNorm() < 0.99 && x(6) > 0.0 && x(7) >= 0.0;
}

bool SwingEstimator::correct(SwingState& x, SwingCovariance& P, const Vec2& y, const Jacobian2& H,
                             const Mat2& R) {
  const Mat2 S = H * P * H.transpose() + R;
  const double det = S.determinant();
  if (!std::isfinite(det) || det <= 1e-300) return false;
  Eigen::Matrix<double, kSwingStates, 2> K = P * H.transpose() * S.inverse();
  // mu is never corrected by the swing (at hover it is ambiguous with the swing's amplitude,
  // and it drifted to its bound); L only while identifying: considered, not corrected
  K.row(7).setZero();
  if (parameters_held()) K.row(6).setZero();
  SwingState xc = x + K * y;
  // the identified values stay in their stated range around the configured ones
  const double unclamped_length = xc(6);
  xc(6) = std::clamp(xc(6), p_.min_fraction * p_.load_length, p_.max_fraction * p_.load_length);
  const double mu0 = p_.load_mass / p_.vehicle_mass;
  xc(7) = std::clamp(xc(7), p_.min_fraction * mu0, p_.max_fraction * mu0);
  // Joseph form: P stays symmetric positive semi-definite
  const SwingCovariance IKH = SwingCovariance::Identity() - K * H;
  SwingCovariance Pc = IKH * P * IKH.transpose() + K * R * K.transpose();
  if (xc(6) != unclamped_length) {
    // a cable held at a bound of its range keeps its spread (it would collapse there and
    // hold the identifier at the bound for good), without its cross-covariances
    const double spread = P(6, 6);
    Pc.row(6).setZero();
    Pc.col(6).setZero();
    Pc(6, 6) = spread;
  }
  if (!xc.allFinite() || !Pc.allFinite()) return false;
  x = xc;
  P = 0.5 * (Pc + Pc.transpose());
  // a correction that would leave the admissible set is taken to its edge (dropped, a swing
  // the samples contradict would go on unchecked)
  if (!admissible(x)) {
    project(x, P);
    ++projected_;
  }
  return true;
}

void SwingEstimator::update(const Vec3& f_B, const Vec3& rpy, double dt, double thrust) {
  step(f_B, rpy, dt, thrust, true);
}

void SwingEstimator::predict(const Vec3& f_B, const Vec3& rpy, double dt) {
  step(f_B, rpy, dt, 0.0, false);
}

void SwingEstimator::step(const Vec3& f_B, const Vec3& rpy, double dt, double thrust,
                          bool correct_now) {
  if (!f_B.allFinite() || !rpy.allFinite() || !(dt > 0.0) || dt > 1.0) {
    ++skipped_;
    return;
  }
  const Mat3 R_NB = quaternion_zyx(rpy.x(), rpy.y(), rpy.z()).toRotationMatrix();
  const Vec3 s = -(R_NB * f_B);  // g e_z - a_p: the effective gravity at the suspension point
  // its mean over about a swing period (first order), where a restart finds the cable; of
  // samples between 0.3 g and 3 g (a wild one is left out of it)
  const double period = 2.0 * std::numbers::pi * std::sqrt(x_(6) / p_.gravity);
  const double s_norm = s.norm();
  if (s_norm > 0.3 * p_.gravity && s_norm < 3.0 * p_.gravity) {
    if (!have_s_mean_) {
      s_mean_ = s;
      have_s_mean_ = true;
    } else if (std::isfinite(period)) {
      s_mean_ += (dt / (period + dt)) * (s - s_mean_);
    }
  }

  // predict: RK4 of the mean; F, the Jacobian of the RK4 step, by central differences
  auto rk4 = [&](const SwingState& x0) {
    SwingState x1 =
        rk4_step(x0, dt, [&](const SwingState& x) -> SwingState { return derivative(x, s); });
    // the UAV's drag after its velocity changed by dv: the air relative to it, read from b,
    // less dv (a steady wind), through the same quadratic law
    if (p_.drag_area > 0.0 && velocity_change_.squaredNorm() > 0.0) {
      const double k_u = 0.5 * p_.air_density * p_.drag_area;
      const Vec3 f_u(p_.vehicle_mass * x0(4), p_.vehicle_mass * x0(5), 0.0);
      const double magnitude = std::sqrt(f_u.squaredNorm() + 1e-6);
      const Vec3 air = f_u / std::sqrt(k_u * magnitude) - velocity_change_;
      const Vec3 b = k_u * air.norm() * air / p_.vehicle_mass;
      x1(4) = b.x();
      x1(5) = b.y();
    }
    return x1;
  };
  const SwingCovariance F = central_jacobian<kSwingStates>(rk4, x_);
  SwingState x = rk4(x_);
  SwingCovariance Q = SwingCovariance::Zero();
  // white acceleration on u (and the accelerometer's noise through s / L), a walk on b
  const double sigma_a = accel_sigma();
  const double qu = p_.swing_noise * p_.swing_noise + std::pow(sigma_a / x_(6), 2.0) * dt;
  Q(2, 2) = Q(3, 3) = qu * dt;
  Q(0, 0) = Q(1, 1) = qu * dt * dt * dt / 3.0;
  Q(0, 2) = Q(2, 0) = Q(1, 3) = Q(3, 1) = qu * dt * dt / 2.0;
  Q(4, 4) = Q(5, 5) = p_.bias_walk * p_.bias_walk * dt;
  if (!parameters_held()) {
    const double wl = p_.parameter_walk * p_.load_length;
    const double wm = p_.parameter_walk * p_.load_mass / p_.vehicle_mass;
    Q(6, 6) = wl * wl * dt;
    Q(7, 7) = wm * wm * dt;
  }
  SwingCovariance P = F * P_ * F.transpose() + Q;
  F_ = F;  // the step's prediction, for a smoother
  x_pred_ = x;
  P_pred_ = P;
  if (!correct_now) {  // no new sample: predicted on the last one, held
    accept(x, P);
    return;
  }

  // correct with the accelerometer's body x and y
  const Jacobian2 H = central_jacobian<2>(
      [&](const SwingState& xs) { return Vec2(measurement(xs, s, R_NB).head<2>()); }, x);
  const Vec2 y = f_B.head<2>() - measurement(x, s, R_NB).head<2>();
  const Mat2 R = Mat2::Identity() * (sigma_a * sigma_a);
  // the samples' consistency with the estimate: the normalized innovation squared against
  // the 2-dof chi-square's 1e-5 tail (23); a run of them for restart_after seconds means
  // the estimate has left the swing the samples show
  const Mat2 S = H * P * H.transpose() + R;
  const double nis = y.dot(S.ldlt().solve(y));
  inconsistent_time_ = std::isfinite(nis) && nis > 23.0 ? inconsistent_time_ + dt : 0.0;
  if (p_.adaptive_noise) {
    // covariance matching: E[y y'] = H P H' + R, per axis, through a first-order filter
    const double sample = 0.5 * (y.squaredNorm() - (H * P * H.transpose()).trace());
    const double a = std::min(1.0, dt / p_.adaptive_time);
    const double v = (1.0 - a) * noise_var_ + a * sample;
    if (std::isfinite(v))
      noise_var_ = std::clamp(v, kMinAdaptiveNoise * kMinAdaptiveNoise,
                              kMaxAdaptiveNoise * kMaxAdaptiveNoise);
  }
  if (!correct(x, P, y, H, R)) ++skipped_;

  // the payload's weight from the static tension: the cable's pull along the vertical is
  // T n_z = m_c f_N,z + thrust (R_NB e_z)_z (the wind's vertical force neglected), and
  // T = m_L (n . s + L |n'|^2), so each sample gives mu; a scalar Kalman update of mu alone
  // (its cross-covariances dropped: the swing states never learn from it)
  const bool thrust_known = p_.use_thrust && std::isfinite(thrust) && thrust > 0.0 && thrust < 1e6;
  if (thrust_known && !parameters_held() && admissible(x)) {
    Vec3 f_N = R_NB * f_B;
    if (vertical_bias_sigma_ >= 0.0) f_N.z() -= vertical_bias_;  // the INS's vertical bias
    const Vec3 n = direction(x), nd = direction_rate(x);
    const double per_mass = n.z() * (n.dot(effective_gravity(x, s)) + x(6) * nd.squaredNorm());
    if (per_mass > 0.5 * p_.gravity) {
      const double mu_obs =
          (p_.vehicle_mass * f_N.z() + thrust * R_NB(2, 2)) / (p_.vehicle_mass * per_mass);
      const double r = std::pow(p_.thrust_noise / p_.gravity, 2.0);
      const double k = P(7, 7) / (P(7, 7) + r);
      const double mu0 = p_.load_mass / p_.vehicle_mass;
      const double mu =
          std::clamp(x(7) + k * (mu_obs - x(7)), p_.min_fraction * mu0, p_.max_fraction * mu0);
      if (std::isfinite(mu)) {
        x(7) = mu;
        const double p77 = (1.0 - k) * P(7, 7);
        P.row(7).setZero();
        P.col(7).setZero();
        P(7, 7) = p77;
      }
    }
  }
  accept(x, P);
  if (inconsistent_time_ >= kRestartAfter) restart();
}

void SwingEstimator::restart() {
  // hanging straight and still with the initial spread; the disturbance, the cable and the
  // payload it holds are kept, the latter two's spread opened again to the initial one so
  // that the identifier can move
  const SwingState kept = x_;
  const SwingCovariance before = P_;  // L's and mu's spread
  const std::size_t skipped = skipped_, projected = projected_, restarts = restarts_ + 1,
                    quasi_static = quasi_static_restarts_;
  const double noise = noise_var_;  // the adapted noise is the sensor's, not the swing's
  const Vec3 s_mean = s_mean_;
  const bool have_s_mean = have_s_mean_;
  reset();
  noise_var_ = noise;
  skipped_ = skipped;
  projected_ = projected;
  restarts_ = restarts;
  quasi_static_restarts_ = quasi_static;
  s_mean_ = s_mean;
  have_s_mean_ = have_s_mean;
  // the disturbance b too (a steady wind read as swing would feed the damping), if finite,
  // with its initial spread (what threw the estimate off may have thrown b off too)
  if (kept.segment<2>(4).allFinite()) x_.segment<2>(4) = kept.segment<2>(4);
  x_(6) = kept(6);
  x_(7) = kept(7);
  P_(6, 6) = std::isfinite(before(6, 6)) ? std::max(before(6, 6), P_(6, 6)) : P_(6, 6);
  P_(7, 7) = std::isfinite(before(7, 7)) ? std::max(before(7, 7), P_(7, 7)) : P_(7, 7);
  // the cable along the mean effective gravity (with the load's drag at rest relative to the
  // vehicle), where it is within 60 deg of the vertical: the quasi-static direction
  if (have_s_mean_ && x_.allFinite()) {
    const Vec3 g = effective_gravity(x_, s_mean_);
    const double n = g.norm();
    if (std::isfinite(n) && n > 0.0 && g.z() / n > 0.5) {
      x_(0) = g.x() / n;
      x_(1) = g.y() / n;
      ++quasi_static_restarts_;
    }
  }
}

void SwingEstimator::accept(SwingState& x, SwingCovariance& P) {
  if (!x.allFinite() || !P.allFinite()) {
    // a step that lost its numbers starts the swing again (held instead, the next step
    // would start from the same state and fail the same way)
    restart();
    return;
  }
  // a state beyond the admissible set is brought back to its edge, not dropped (dropped, the
  // next step starts from the same edge and is dropped too: the estimate froze there)
  if (!admissible(x)) {
    project(x, P);
    ++projected_;
  }
  x_ = x;
  P_ = P;
  velocity_change_.setZero();  // applied
}

void SwingEstimator::project(SwingState& x, SwingCovariance& P) const {
  // n_h inside the disc |n_h|^2 < 0.99 that admissible() asks, its outward rate removed
  constexpr double kEdge = 0.98;
  const double r2 = x.head<2>().squaredNorm();
  if (!(r2 < kEdge)) {
    x.head<2>() *= std::sqrt(kEdge / r2);
    const Vec2 out = x.head<2>().normalized();
    const double outward = x.segment<2>(2).dot(out);
    if (outward > 0.0) x.segment<2>(2) -= outward * out;
  }
  const double mu0 = p_.load_mass / p_.vehicle_mass;
  x(6) = std::clamp(x(6), p_.min_fraction * p_.load_length, p_.max_fraction * p_.load_length);
  x(7) = std::clamp(x(7), p_.min_fraction * mu0, p_.max_fraction * mu0);
  // the swing's spread at least its initial one again, so that the samples pull it back (a
  // larger diagonal keeps P positive semi-definite)
  const double sa = p_.initial_angle * p_.initial_angle, sr = p_.initial_rate * p_.initial_rate;
  for (int i = 0; i < 2; ++i) {
    P(i, i) = std::max(P(i, i), sa);
    P(2 + i, 2 + i) = std::max(P(2 + i, 2 + i), sr);
  }
}

void SwingEstimator::correct_angles(const LoadAngles& a, double noise) {
  if (!std::isfinite(a.phi) || !std::isfinite(a.theta) || !(noise > 0.0) || std::abs(a.phi) > 1.4 ||
      std::abs(a.theta) > 1.4) {
    ++skipped_;
    return;
  }
  // the encoders read n_h = (sin theta, -sin phi cos theta) directly
  const Vec2 z(std::sin(a.theta), -std::sin(a.phi) * std::cos(a.theta));
  Jacobian2 H = Jacobian2::Zero();
  H(0, 0) = H(1, 1) = 1.0;
  const Mat2 R = Mat2::Identity() * (noise * noise);
  SwingState x = x_;
  SwingCovariance P = P_;
  if (correct(x, P, Vec2(z - x.head<2>()), H, R)) {
    x_ = x;
    P_ = P;
  } else {
    ++skipped_;
  }
}

LoadAngles SwingEstimator::angles() const { return angles_of(x_); }

Vec2 SwingEstimator::angle_sigma() const { return angle_sigma_of(x_, P_); }

LoadAngles SwingEstimator::angles_of(const SwingState& x) {
  const Vec3 n = direction(x), nd = direction_rate(x);
  // n = (sin th, -sin ph cos th, cos ph cos th)
  const double theta = std::asin(std::clamp(n.x(), -1.0, 1.0));
  const double phi = std::atan2(-n.y(), n.z());
  const double ct = std::cos(theta), cp = std::cos(phi), sp = std::sin(phi);
  const double theta_dot = nd.x() / ct;
  // dn_y/dt = -cos ph cos th phi_dot + sin ph sin th theta_dot
  const double phi_dot = (sp * std::sin(theta) * theta_dot - nd.y()) / (cp * ct);
  return LoadAngles{phi, theta, phi_dot, theta_dot};
}

Vec2 SwingEstimator::angle_sigma_of(const SwingState& x, const SwingCovariance& P) {
  // to first order at small angles: theta ~ n_x, phi ~ -n_y / n_z
  const double nz = nz_of(x);
  return Vec2(std::sqrt(std::max(P(1, 1), 0.0)) / nz, std::sqrt(std::max(P(0, 0), 0.0)));
}

double SwingEstimator::length_sigma() const { return std::sqrt(std::max(P_(6, 6), 0.0)); }

double SwingEstimator::load_mass_sigma() const {
  const double filter = std::sqrt(std::max(P_(7, 7), 0.0)) * p_.vehicle_mass;
  if (!p_.identify || !p_.use_thrust) return filter;
  // the static tension reads the thrust map's error and the z bias as weight
  const double total = p_.vehicle_mass + load_mass();
  const double map = p_.thrust_map_error * total;
  const double z_bias = vertical_bias_sigma_ >= 0.0 ? vertical_bias_sigma_ : p_.accel_bias;
  const double bias = z_bias * p_.vehicle_mass / p_.gravity;
  return std::sqrt(filter * filter + map * map + bias * bias);
}

}  // namespace slung
