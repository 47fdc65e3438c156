#include "slung/model/wind.hpp"

#include <Eigen/Cholesky>
#include <Eigen/LU>
#include <algorithm>
#include <cmath>
#include <numbers>
#include <unsupported/Eigen/KroneckerProduct>
#include <unsupported/Eigen/MatrixFunctions>

namespace slung {
namespace {
constexpr double kFt = 0.3048;
constexpr double kPi = std::numbers::pi;
}  // namespace

DrydenScales dryden_scales(const DrydenParams& p) {
  const double h = std::max(p.altitude / kFt, 10.0);  // [ft]
  const double k = 0.177 + 0.000823 * h;
  DrydenScales s{};
  s.L_w = h * kFt;
  s.L_u = s.L_v = h / std::pow(k, 1.2) * kFt;
  s.sigma_w = 0.1 * p.wind_speed_20ft;
  s.sigma_u = s.sigma_v = s.sigma_w / std::pow(k, 0.4);
  return s;
}

double dryden_psd(const DrydenParams& p, int channel, double w) {
  const DrydenScales s = dryden_scales(p);
  const double V = std::max(p.airspeed, 0.5);
  if (channel == 0) {
    const double x = s.L_u * w / V;
    return s.sigma_u * s.sigma_u * 2.0 * s.L_u / (kPi * V) / (1.0 + x * x);
  }
  const double L = channel == 1 ? s.L_v : s.L_w;
  const double sigma = channel == 1 ? s.sigma_v : s.sigma_w;
  const double x = L * w / V;
  return sigma * sigma * L / (kPi * V) * (1.0 + 3.0 * x * x) / ((1.0 + x * x) * (1.0 + x * x));
}

// ---- random numbers ---------------------------------------------------------------------

NormalRandom::NormalRandom(std::uint64_t s) { seed(s); }

void NormalRandom::seed(std::uint64_t s) {
  // splitmix64 fills the state
  for (auto& word : s_) {
    s += 0x9E3779B97F4A7C15ull;
    std::uint64_t z = s;
    z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ull;
    z = (z ^ (z >> 27)) * 0x94D049BB133111EBull;
    word = z ^ (z >> 31);
  }
  has_spare_ = false;
}

double NormalRandom::uniform() {
  auto rotl = [](std::uint64_t x, int k) { return (x << k) | (x >> (64 - k)); };
  const std::uint64_t result = rotl(s_[1] * 5, 7) * 9;
  const std::uint64_t t = s_[1] << 17;
  s_[2] ^= s_[0];
  s_[3] ^= s_[1];
  s_[1] ^= s_[2];
  s_[0] ^= s_[3];
  s_[2] ^= t;
  s_[3] = rotl(s_[3], 45);
  return (static_cast<double>(result >> 11) + 0.5) * 0x1.0p-53;
}

double NormalRandom::normal() {
  if (has_spare_) {
    has_spare_ = false;
    return spare_;
  }
  const double r = std::sqrt(-2.0 * std::log(uniform()));
  const double a = 2.0 * kPi * uniform();
  spare_ = r * std::sin(a);
  has_spare_ = true;
  return r * std::cos(a);
}

// ---- Dryden -----------------------------------------------------------------------------

DrydenTurbulence::DrydenTurbulence(const DrydenParams& params, double dt)
    : params_(params), scales_(dryden_scales(params)), rng_(params.seed) {
  enabled_ = params.wind_speed_20ft > 0.0;
  const double V = std::max(params.airspeed, 0.5);
  // u: Ornstein-Uhlenbeck, exact: x+ = a x + sigma sqrt(1 - a^2) n
  a_u_ = std::exp(-V * dt / scales_.L_u);
  b_u_ = scales_.sigma_u * std::sqrt(1.0 - a_u_ * a_u_);
  // v, w: (1 + sqrt(3) T s) / (1 + T s)^2 in controllable form, exact discretization (Van Loan)
  for (int c = 0; c < 2; ++c) {
    const double T = (c == 0 ? scales_.L_v : scales_.L_w) / V;
    const double sigma = c == 0 ? scales_.sigma_v : scales_.sigma_w;
    Mat2 A;
    A << 0.0, 1.0, -1.0 / (T * T), -2.0 / T;
    const Vec2 B(0.0, 1.0);
    Vec2 C(1.0 / (T * T), std::sqrt(3.0) / T);
    Eigen::Matrix4d M = Eigen::Matrix4d::Zero();
    M.block<2, 2>(0, 0) = -A * dt;
    M.block<2, 2>(0, 2) = B * B.transpose() * dt;
    M.block<2, 2>(2, 2) = A.transpose() * dt;
    const Eigen::Matrix4d E = M.exp();
    const Mat2 Ad = E.block<2, 2>(2, 2).transpose();
    Mat2 Qd = Ad * E.block<2, 2>(0, 2);
    Qd = 0.5 * (Qd + Qd.transpose());
    // stationary covariance: A P + P A^T + B B^T = 0 (the exact discretization keeps it)
    Eigen::Matrix4d K =
        Eigen::kroneckerProduct(Mat2::Identity(), A) + Eigen::kroneckerProduct(A, Mat2::Identity());
    const Mat2 BBt = B * B.transpose();
    const Eigen::Vector4d vecP =
        K.partialPivLu().solve(-Eigen::Map<const Eigen::Vector4d>(BBt.data()));
    Mat2 P = Eigen::Map<const Mat2>(vecP.data());
    P = 0.5 * (P + P.transpose());
    // scale the output to the model's sigma
    const double var = C.dot(P * C);
    C *= sigma / std::sqrt(var);
    Ad_[c] = Ad;
    Ld_[c] = Eigen::LLT<Mat2>(Qd).matrixL();
    C_[c] = C;
    stationary_[c] = Eigen::LLT<Mat2>(P).matrixL();
  }
  reset();
}

void DrydenTurbulence::reset() {
  rng_.seed(params_.seed);
  gust_N_.setZero();
  x_u_ = 0.0;
  x_[0] = x_[1] = Vec2::Zero();
  if (!enabled_) return;
  // start in the stationary distribution: no warm-up transient
  x_u_ = scales_.sigma_u * rng_.normal();
  for (int c = 0; c < 2; ++c) x_[c] = stationary_[c] * Vec2(rng_.normal(), rng_.normal());
}

const Vec3& DrydenTurbulence::update() {
  if (!enabled_) return gust_N_;
  x_u_ = a_u_ * x_u_ + b_u_ * rng_.normal();
  for (int c = 0; c < 2; ++c) x_[c] = Ad_[c] * x_[c] + Ld_[c] * Vec2(rng_.normal(), rng_.normal());
  const double u = x_u_, v = C_[0].dot(x_[0]), w = C_[1].dot(x_[1]);
  // u along the mean wind heading, v to its right, w down
  const double c = std::cos(params_.heading), s = std::sin(params_.heading);
  gust_N_ << c * u - s * v, s * u + c * v, w;
  return gust_N_;
}

Vec3 drag_force(const Vec3& air_N, const Vec3& v_N, double drag_area, double rho) {
  const Vec3 rel = air_N - v_N;
  return 0.5 * rho * drag_area * rel.norm() * rel;
}

}  // namespace slung
