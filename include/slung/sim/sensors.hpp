#pragma once
// What the controller measures in flight (paper Sec. 5.1: GNSS/INS from the autopilot and two
// magnetic encoders on the load's gimbal): noisy, sampled, delayed position and velocity,
// noisy and quantized load angles, and angle rates by filtered differentiation of the
// measured angles. With `enabled = false` the controller sees the true state (the paper's
// simulation).

#include <Eigen/Geometry>
#include <cstddef>
#include <cstdint>
#include <vector>

#include "slung/control/angle_rate_filter.hpp"
#include "slung/core/types.hpp"
#include "slung/estimation/measurement.hpp"
#include "slung/model/plant.hpp"
#include "slung/model/wind.hpp"

namespace slung {

struct GnssInsParams {
  double position_noise = 0.0;  ///< 1-sigma per axis [m]
  double velocity_noise = 0.0;  ///< 1-sigma per axis [m/s]
  double rate = 0.0;            ///< sample rate [Hz], held between samples (0 = every step)
  double latency = 0.0;         ///< delay [s], rounded to whole control steps
};

struct EncoderParams {
  double noise = 0.0;               ///< 1-sigma angle noise [rad]
  double resolution = 0.0;          ///< quantization step [rad] (0 = none); 12 bit = 2 pi / 4096
  double rate = 0.0;                ///< sample rate [Hz] (0 = every step)
  double rate_filter_cutoff = 3.0;  ///< cut-off of the filtered differentiation [Hz]
  double dropout_start = -1.0;      ///< [s] the encoders give nothing from here ...
  double dropout_end = -1.0;        ///< ... to here [s] (start < 0: no dropout)
  double dropout_fade = 1.0;        ///< [s] the controller's angle estimate fades to 0 over this
};

/// A GNSS receiver on the payload (position and velocity of the load), as ArduPilot's
/// slung-payload support flies with (a second autopilot on the payload, 10 Hz).
struct PayloadGnssParams {
  bool enabled = false;  ///< false: no payload GNSS (controllers derive it from the load angles)
  double position_noise = 0.0;  ///< 1-sigma per axis [m]
  double velocity_noise = 0.0;  ///< 1-sigma per axis [m/s]
  double rate = 0.0;            ///< sample rate [Hz], held between samples (0 = every step)
  double latency = 0.0;         ///< delay [s], rounded to whole control steps
};

/// The autopilot's inertial measurement unit, as it reports it: the accelerometer's
/// specific force and the gyro's body rates in body axes (FRD), each with white noise, a
/// constant bias drawn once per run and a bias random walk, sampled at its rate and held
/// between samples. The specific force is the average over the control period before the
/// sample (a delta-velocity IMU: (v_k - v_{k-1}) / T - g in NED, rotated into the body at
/// t_k), so it carries the cable's pull on the UAV that the swing estimator reads.
struct ImuParams {
  bool enabled = false;           ///< false: no IMU in the measurement (imu_valid false)
  double rate = 0.0;              ///< sample rate [Hz] (0 = every control step)
  double accel_noise = 0.0;       ///< 1-sigma per axis and sample [m/s^2]
  double accel_bias = 0.0;        ///< 1-sigma of the bias per axis, drawn once [m/s^2]
  double accel_bias_drift = 0.0;  ///< bias random walk [m/s^2 / sqrt(s)]
  double gyro_noise = 0.0;        ///< 1-sigma per axis and sample [rad/s]
  double gyro_bias = 0.0;         ///< 1-sigma of the bias per axis, drawn once [rad/s]
  double gyro_bias_drift = 0.0;   ///< bias random walk [rad/s / sqrt(s)]
};

struct SensorParams {
  bool enabled = false;
  GnssInsParams gnss;
  EncoderParams encoders;
  PayloadGnssParams payload;
  ImuParams imu;
  std::uint64_t seed = 1;
};

/// What an ideal IMU would read at a sample: the period-averaged specific force and the
/// body rates, in body axes, and the attitude (body to NED) they are resolved in.
struct ImuTruth {
  Vec3 specific_force_B = Vec3::Zero();  ///< [m/s^2]
  Vec3 rate_B = Vec3::Zero();            ///< [rad/s]
  Eigen::Quaterniond q_NB = Eigen::Quaterniond::Identity();
};

/// The IMU: its own random stream (so that adding it changes no other sensor's noise).
class Imu {
 public:
  Imu(const ImuParams& params, double dt, std::uint64_t seed);
  void reset();
  /// One control step at time t [s]: sample the truth if due and return what it reports;
  /// true if it sampled (false: the last sample held).
  bool measure(const ImuTruth& truth, double t, Vec3& specific_force_B, Vec3& rate_B);
  /// The held sample (core/loop_state.hpp).
  void visit_state(StateVisitor& v) {
    v("specific_force_B", held_f_);
    v("rate_B", held_w_);
  }
  const Vec3& accel_bias() const { return accel_bias_; }
  const Vec3& gyro_bias() const { return gyro_bias_; }

 private:
  ImuParams params_;
  double dt_;
  std::uint64_t seed_;
  NormalRandom rng_;
  Vec3 accel_bias_ = Vec3::Zero(), gyro_bias_ = Vec3::Zero();
  Vec3 held_f_ = Vec3::Zero(), held_w_ = Vec3::Zero();
  double next_ = 0.0;
};

/// A position-velocity receiver: white noise, sampled at its rate and held between samples,
/// then delayed by whole control steps (the GNSS/INS of the UAV, the payload's GNSS).
class PositionVelocitySensor {
 public:
  /// dt: the control period [s]; the delay line is allocated here, once.
  PositionVelocitySensor(const GnssInsParams& params, double dt);
  void reset(const Vec3& p, const Vec3& v);
  /// One control step at time t [s]: sample the true (p, v) if due, drawing the noise from
  /// rng, and move the delay line on.
  void measure(const Vec3& p, const Vec3& v, double t, NormalRandom& rng);
  const Vec3& position() const { return p_line_[(head_ + 1) % p_line_.size()]; }
  const Vec3& velocity() const { return v_line_[(head_ + 1) % v_line_.size()]; }
  std::size_t delay_steps() const { return p_line_.size() - 1; }
  /// The held sample and the delay line (core/loop_state.hpp).
  void visit_state(StateVisitor& v);

 private:
  GnssInsParams params_;
  double eps_;
  std::vector<Vec3> p_line_, v_line_;  // the held samples of the last delay + 1 steps (ring)
  std::size_t head_ = 0;
  double next_ = 0.0;
  Vec3 held_p_ = Vec3::Zero(), held_v_ = Vec3::Zero();
};

class SensorSuite {
 public:
  /// dt: the control period [s]; cable_length: the true L [m] (the payload GNSS measures
  /// the load at p + L n). Delay lines are allocated here, once.
  SensorSuite(const SensorParams& params, double dt, double cable_length = 0.0);

  void reset(const PlantState& initial);

  /// Measure the true state at control step k (time t [s]).
  const Measurement& measure(const PlantState& truth, double t);
  /// The same step's IMU sample and attitude (after measure()); the truth when sensors are
  /// off, nothing when the IMU is.
  const Measurement& measure_imu(const ImuTruth& truth, double t);
  const Imu& imu() const { return imu_; }

  const Measurement& last() const { return out_; }
  std::size_t gnss_delay_steps() const { return gnss_.delay_steps(); }
  /// The delay lines, held samples and the rate filter of the sensors in use
  /// (core/loop_state.hpp); none with the sensors off; the payload receiver's only with
  /// `payload` (the loop analysis leaves out one that no part reads).
  void visit_state(StateVisitor& v, bool payload = true);

 private:
  SensorParams params_;
  double dt_;
  NormalRandom rng_;  // the GNSS/INS and the encoders draw from it, in that order
  PositionVelocitySensor gnss_;
  double length_ = 0.0;
  NormalRandom payload_rng_;  // its own stream: the other sensors' noise unchanged
  PositionVelocitySensor payload_;
  double next_encoder_ = 0.0;
  Vec2 held_angles_ = Vec2::Zero();
  AngleRateFilter rates_;
  Vec2 last_valid_ = Vec2::Zero();
  double dropout_since_ = -1.0;
  Imu imu_;
  Measurement out_;
};

/// The quantizer of an encoder: round to the nearest multiple of the resolution.
double quantize(double angle, double resolution);

}  // namespace slung
