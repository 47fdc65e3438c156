#include "slung/sim/sensors.hpp"

#include <algorithm>
#include <cmath>

#include "slung/core/math.hpp"
#include "slung/model/attitude.hpp"

namespace slung {

double quantize(double angle, double resolution) {
  if (!(resolution > 0.0)) return angle;
  return resolution * std::round(angle / resolution);
}

PositionVelocitySensor::PositionVelocitySensor(const GnssInsParams& params, double dt)
    : params_(params), eps_(1e-9 * dt) {
  const auto delay = static_cast<std::size_t>(std::max(0.0, std::round(params.latency / dt)));
  p_line_.resize(delay + 1);
  v_line_.resize(delay + 1);
}

void PositionVelocitySensor::reset(const Vec3& p, const Vec3& v) {
  std::fill(p_line_.begin(), p_line_.end(), p);
  std::fill(v_line_.begin(), v_line_.end(), v);
  head_ = 0;
  next_ = 0.0;
  held_p_ = p;
  held_v_ = v;
}

void PositionVelocitySensor::measure(const Vec3& p, const Vec3& v, double t, NormalRandom& rng) {
  const GnssInsParams& g = params_;
  if (g.rate <= 0.0 || t + eps_ >= next_) {
    held_p_ = p + g.position_noise * Vec3(rng.normal(), rng.normal(), rng.normal());
    held_v_ = v + g.velocity_noise * Vec3(rng.normal(), rng.normal(), rng.normal());
    if (g.rate > 0.0) next_ += 1.0 / g.rate;
  }
  head_ = (head_ + 1) % p_line_.size();
  p_line_[head_] = held_p_;
  v_line_[head_] = held_v_;
}

void PositionVelocitySensor::visit_state(StateVisitor& v) {
  v("held_p_N", held_p_, StateKind::kPositionN);
  v("held_v_N", held_v_);
  const std::size_t n = p_line_.size();
  for (std::size_t j = 0; j < n; ++j) {  // newest first
    const std::size_t i = (head_ + n - j) % n;
    v("p_N", p_line_[i], StateKind::kPositionN, static_cast<int>(j));
    v("v_N", v_line_[i], StateKind::kValue, static_cast<int>(j));
  }
}

namespace {
constexpr std::uint64_t kPayloadStream = 0x9e3779b97f4a7c15ull;  // seed offset of its noise
constexpr std::uint64_t kImuStream = 0xd1b54a32d192ed03ull;      // the IMU's own stream

GnssInsParams receiver(const PayloadGnssParams& p) {
  return GnssInsParams{p.position_noise, p.velocity_noise, p.rate, p.latency};
}
}  // namespace

// ---- the IMU ------------------------------------------------------------------------------

Imu::Imu(const ImuParams& params, double dt, std::uint64_t seed)
    : params_(params), dt_(dt), seed_(seed), rng_(seed) {
  reset();
}

void Imu::reset() {
  rng_.seed(seed_);
  for (int i = 0; i < 3; ++i) accel_bias_(i) = params_.accel_bias * rng_.normal();
  for (int i = 0; i < 3; ++i) gyro_bias_(i) = params_.gyro_bias * rng_.normal();
  next_ = 0.0;
}

bool Imu::measure(const ImuTruth& truth, double t, Vec3& f_B, Vec3& w_B) {
  const double eps = 1e-9 * dt_;
  const bool sample = params_.rate <= 0.0 || t + eps >= next_;
  if (sample) {
    // the bias walks over the time since the last sample, then the sample's white noise
    const double since = params_.rate > 0.0 ? 1.0 / params_.rate : dt_;
    const double walk = t > eps ? std::sqrt(since) : 0.0;
    for (int i = 0; i < 3; ++i) accel_bias_(i) += params_.accel_bias_drift * walk * rng_.normal();
    for (int i = 0; i < 3; ++i) gyro_bias_(i) += params_.gyro_bias_drift * walk * rng_.normal();
    for (int i = 0; i < 3; ++i)
      held_f_(i) = truth.specific_force_B(i) + accel_bias_(i) + params_.accel_noise * rng_.normal();
    for (int i = 0; i < 3; ++i)
      held_w_(i) = truth.rate_B(i) + gyro_bias_(i) + params_.gyro_noise * rng_.normal();
    if (params_.rate > 0.0) next_ += 1.0 / params_.rate;
  }
  f_B = held_f_;
  w_B = held_w_;
  return sample;
}

// ---- the suite --------------------------------------------------------------------------

SensorSuite::SensorSuite(const SensorParams& params, double dt, double cable_length)
    : params_(params),
      dt_(dt),
      rng_(params.seed),
      gnss_(params.gnss, dt),
      length_(cable_length),
      payload_rng_(params.seed ^ kPayloadStream),
      payload_(receiver(params.payload), dt),
      rates_(params.encoders.rate_filter_cutoff, dt),
      imu_(params.imu, dt, params.seed ^ kImuStream) {}

void SensorSuite::reset(const PlantState& x) {
  rng_.seed(params_.seed);
  gnss_.reset(x.p_N, x.v_N);
  next_encoder_ = 0.0;
  const LoadAngles a = load_angles(x);
  held_angles_ = last_valid_ = Vec2(a.phi, a.theta);
  rates_.reset(held_angles_, Vec2(a.phi_dot, a.theta_dot));
  dropout_since_ = -1.0;
  payload_rng_.seed(params_.seed ^ kPayloadStream);
  payload_.reset(x.p_N + length_ * x.n_N, x.v_N + length_ * x.n_dot_N);
  imu_.reset();
  out_ = Measurement{};
  out_.p_N = x.p_N;
  out_.v_N = x.v_N;
  out_.load = a;
  out_.payload_p_N = payload_.position();
  out_.payload_v_N = payload_.velocity();
  out_.payload_valid = length_ > 0.0;
}

const Measurement& SensorSuite::measure_imu(const ImuTruth& truth, double t) {
  out_.imu_valid = !params_.enabled || params_.imu.enabled;
  out_.attitude_rpy = euler_zyx(truth.q_NB);
  if (!params_.enabled) {
    out_.specific_force_B = truth.specific_force_B;
    out_.rate_B = truth.rate_B;
    out_.imu_new = true;
  } else if (params_.imu.enabled) {
    out_.imu_new = imu_.measure(truth, t, out_.specific_force_B, out_.rate_B);
  } else {
    out_.specific_force_B = out_.rate_B = Vec3::Zero();
  }
  return out_;
}

const Measurement& SensorSuite::measure(const PlantState& x, double t) {
  if (!params_.enabled) {
    out_.p_N = x.p_N;
    out_.v_N = x.v_N;
    out_.load = load_angles(x);
    out_.load_valid = true;
    out_.load_new = true;
    out_.payload_p_N = x.p_N + length_ * x.n_N;
    out_.payload_v_N = x.v_N + length_ * x.n_dot_N;
    out_.payload_valid = length_ > 0.0;
    return out_;
  }
  const EncoderParams& e = params_.encoders;
  const double eps = 1e-9 * dt_;

  // GNSS/INS, then the payload's GNSS (its own noise, rate and latency)
  gnss_.measure(x.p_N, x.v_N, t, rng_);
  out_.p_N = gnss_.position();
  out_.v_N = gnss_.velocity();
  out_.payload_valid = params_.payload.enabled && length_ > 0.0;
  if (out_.payload_valid) {
    payload_.measure(x.p_N + length_ * x.n_N, x.v_N + length_ * x.n_dot_N, t, payload_rng_);
    out_.payload_p_N = payload_.position();
    out_.payload_v_N = payload_.velocity();
  }

  // encoders: noise and quantization at their rate; rates by filtered differentiation
  const bool dropout =
      e.dropout_start >= 0.0 && t + eps >= e.dropout_start && t + eps < e.dropout_end;
  out_.load_new = false;
  if (!dropout) {
    if (e.rate <= 0.0 || t + eps >= next_encoder_) {
      out_.load_new = true;
      const LoadAngles a = load_angles(x);
      held_angles_ = Vec2(quantize(a.phi + e.noise * rng_.normal(), e.resolution),
                          quantize(a.theta + e.noise * rng_.normal(), e.resolution));
      if (e.rate > 0.0) next_encoder_ += 1.0 / e.rate;
    }
    if (dropout_since_ >= 0.0) {
      // back from a dropout: restart the differentiator at the new angles
      rates_.reset(held_angles_);
      dropout_since_ = -1.0;
    }
    rates_.update(held_angles_);
    last_valid_ = held_angles_;
    const Vec2& w = rates_.rates();
    out_.load = LoadAngles{held_angles_(0), held_angles_(1), w(0), w(1)};
    out_.load_valid = true;
  } else {
    // no data: the estimate fades from the last valid angles to the load hanging straight
    if (dropout_since_ < 0.0) dropout_since_ = t;
    const double fade = e.dropout_fade > 0.0
                            ? std::clamp(1.0 - (t - dropout_since_) / e.dropout_fade, 0.0, 1.0)
                            : 0.0;
    const double w = smoothstep(fade);
    out_.load = LoadAngles{w * last_valid_(0), w * last_valid_(1), 0.0, 0.0};
    out_.load_valid = false;
  }
  return out_;
}

void SensorSuite::visit_state(StateVisitor& v, bool payload) {
  if (!params_.enabled) return;
  {
    const StateVisitor::Scope s(v, "gnss.");
    gnss_.visit_state(v);
  }
  if (payload && params_.payload.enabled && length_ > 0.0) {
    const StateVisitor::Scope s(v, "payload_gnss.");
    payload_.visit_state(v);
  }
  {
    const StateVisitor::Scope s(v, "encoders.");
    v("held", held_angles_);
    rates_.visit_state(v);
  }
  if (params_.imu.enabled) {
    const StateVisitor::Scope s(v, "imu.");
    imu_.visit_state(v);
  }
}

}  // namespace slung
