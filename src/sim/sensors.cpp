#include "slung/sim/sensors.hpp"

#include <algorithm>
#include <cmath>

#include "slung/core/math.hpp"

namespace slung {

double quantize(double angle, double resolution) {
  if (!(resolution > 0.0)) return angle;
  return resolution * std::round(angle / resolution);
}

namespace {
constexpr std::uint64_t kPayloadStream = 0x9e3779b97f4a7c15ull;  // seed offset of its noise
}

SensorSuite::SensorSuite(const SensorParams& params, double dt, double cable_length)
    : params_(params),
      dt_(dt),
      rng_(params.seed),
      length_(cable_length),
      payload_rng_(params.seed ^ kPayloadStream),
      rates_(params.encoders.rate_filter_cutoff, dt) {
  delay_ = static_cast<std::size_t>(std::max(0.0, std::round(params.gnss.latency / dt)));
  p_line_.resize(delay_ + 1);
  v_line_.resize(delay_ + 1);
  payload_delay_ = static_cast<std::size_t>(std::max(0.0, std::round(params.payload.latency / dt)));
  lp_line_.resize(payload_delay_ + 1);
  lv_line_.resize(payload_delay_ + 1);
}

void SensorSuite::reset(const PlantState& x) {
  rng_.seed(params_.seed);
  std::fill(p_line_.begin(), p_line_.end(), x.p_N);
  std::fill(v_line_.begin(), v_line_.end(), x.v_N);
  head_ = 0;
  next_gnss_ = next_encoder_ = 0.0;
  held_p_ = x.p_N;
  held_v_ = x.v_N;
  const LoadAngles a = load_angles(x);
  held_angles_ = last_valid_ = Vec2(a.phi, a.theta);
  rates_.reset(held_angles_, Vec2(a.phi_dot, a.theta_dot));
  dropout_since_ = -1.0;
  payload_rng_.seed(params_.seed ^ kPayloadStream);
  held_lp_ = x.p_N + length_ * x.n_N;
  held_lv_ = x.v_N + length_ * x.n_dot_N;
  std::fill(lp_line_.begin(), lp_line_.end(), held_lp_);
  std::fill(lv_line_.begin(), lv_line_.end(), held_lv_);
  payload_head_ = 0;
  next_payload_ = 0.0;
  out_ = Measurement{x.p_N, x.v_N, a, true, held_lp_, held_lv_, length_ > 0.0};
}

const Measurement& SensorSuite::measure(const PlantState& x, double t) {
  if (!params_.enabled) {
    out_ = Measurement{x.p_N,
                       x.v_N,
                       load_angles(x),
                       true,
                       x.p_N + length_ * x.n_N,
                       x.v_N + length_ * x.n_dot_N,
                       length_ > 0.0};
    return out_;
  }
  const GnssInsParams& g = params_.gnss;
  const EncoderParams& e = params_.encoders;
  const double eps = 1e-9 * dt_;

  // GNSS/INS: sample (with noise) at its rate, then the latency line
  if (g.rate <= 0.0 || t + eps >= next_gnss_) {
    held_p_ = x.p_N + g.position_noise * Vec3(rng_.normal(), rng_.normal(), rng_.normal());
    held_v_ = x.v_N + g.velocity_noise * Vec3(rng_.normal(), rng_.normal(), rng_.normal());
    if (g.rate > 0.0) next_gnss_ += 1.0 / g.rate;
  }
  head_ = (head_ + 1) % p_line_.size();
  p_line_[head_] = held_p_;
  v_line_[head_] = held_v_;
  const std::size_t oldest = (head_ + 1) % p_line_.size();  // delay_ steps back
  out_.p_N = p_line_[oldest];
  out_.v_N = v_line_[oldest];

  // payload GNSS: the load's position and velocity, its own noise, rate and latency
  const PayloadGnssParams& pg = params_.payload;
  if (pg.rate <= 0.0 || t + eps >= next_payload_) {
    held_lp_ = x.p_N + length_ * x.n_N +
               pg.position_noise *
                   Vec3(payload_rng_.normal(), payload_rng_.normal(), payload_rng_.normal());
    held_lv_ = x.v_N + length_ * x.n_dot_N +
               pg.velocity_noise *
                   Vec3(payload_rng_.normal(), payload_rng_.normal(), payload_rng_.normal());
    if (pg.rate > 0.0) next_payload_ += 1.0 / pg.rate;
  }
  payload_head_ = (payload_head_ + 1) % lp_line_.size();
  lp_line_[payload_head_] = held_lp_;
  lv_line_[payload_head_] = held_lv_;
  const std::size_t payload_oldest = (payload_head_ + 1) % lp_line_.size();
  out_.payload_p_N = lp_line_[payload_oldest];
  out_.payload_v_N = lv_line_[payload_oldest];
  out_.payload_valid = pg.enabled && length_ > 0.0;

  // encoders: noise and quantization at their rate; rates by filtered differentiation
  const bool dropout =
      e.dropout_start >= 0.0 && t + eps >= e.dropout_start && t + eps < e.dropout_end;
  if (!dropout) {
    if (e.rate <= 0.0 || t + eps >= next_encoder_) {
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

}  // namespace slung
