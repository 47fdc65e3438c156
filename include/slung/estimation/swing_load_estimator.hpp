#pragma once
// The swing estimator as a load estimator (estimator.type imu, imu+encoders): the
// SwingEstimator on the autopilot's IMU and attitude that the loop flies on, with the
// encoders' angles fused in when they deliver (imu+encoders), and with estimator.identify a
// second filter beside it that identifies the cable length and the payload mass, so that
// its transients never reach the loop; once trusted they retune the loop's filter and the
// damping (docs/estimation.md).

#include <limits>
#include <optional>
#include <string>

#include "slung/estimation/load_estimator.hpp"
#include "slung/estimation/swing_estimator.hpp"

namespace slung {

/// estimator.*: the swing estimator's settings as the flight controller runs it.
struct SwingLoadEstimatorParams {
  /// the filter's noise and identification settings (its model is resolved from the
  /// LoadEstimatorContext: load_length, masses, gravity, drag)
  SwingEstimatorParams filter;
  double encoder_noise = 0.005;  ///< 1-sigma of the fused encoder angles [rad]
  /// retune the input shaper and the delayed feedback to the identified cable and payload
  /// (filter.identify) once they are known to within retune_sigma and differ from the
  /// tuning by more than retune_threshold
  bool retune_damping = true;
  double retune_sigma = 0.03;      ///< 1-sigma of L, a fraction of L, below which L is trusted
  double retune_threshold = 0.02;  ///< relative change of L that retunes [-]
  /// the identified payload mass is trusted by the loop's filter below this 1-sigma (a
  /// fraction of it, systematic errors included) once it differs significantly
  double mass_sigma = 0.25;
  double mass_significance = 3.0;  ///< ... by more than this many of its 1-sigma
  /// identify only while the nominal reference is slower than this (|dr| [m/s]); by
  /// default always: with the manoeuvre's change of drag predicted (set_velocity()) the
  /// step's own large swing gives the cable best (docs/estimation.md)
  double identify_speed = std::numeric_limits<double>::infinity();
  /// ... and while the swing's amplitude sqrt(|n_h|^2 + |n_h'|^2 / w^2) exceeds this [rad]:
  /// a small swing carries too little of the pendulum's frequency against the gusts
  double identify_amplitude = 0.05;
  /// the identifier's random walk of b [m/s^2/sqrt(s)]: slower than the loop's filter's, so
  /// that the wind's force cannot take up part of the swing's pull (which biased L in gusts)
  double identify_bias_walk = 0.1;
  /// Identify first: the damping is held off (mode none, whatever damping.mode says) until
  /// the identifier has this many seconds of swing [s], so that the swing lasts long enough
  /// to carry the cable's frequency (with the damping on it does not: docs/estimation.md);
  /// then the damping retunes to the identified cable and payload and blends in over
  /// damping.switch_time. 0: off (the damping flies from the start).
  double identify_first = 0.0;
  /// ... but never held longer than this flight time [s]: a swing that never reaches the
  /// identifier's gate (a hover in still air) engages the damping on what it has then
  double identify_first_max = 60.0;
  /// ... and the identified cable is taken at the hand-over only when its 1-sigma is under
  /// this fraction of it [-] (else the damping keeps its configured tuning)
  double identify_first_sigma = 0.1;
};

/// The key of SwingLoadEstimatorParams in LoadEstimatorConfig::params.
inline constexpr const char* kSwingEstimatorKey = "swing";

class SwingLoadEstimator final : public CopyableLoadEstimator<SwingLoadEstimator> {
 public:
  /// fuse_encoders: imu+encoders. The model is the context's (controller.model.*).
  SwingLoadEstimator(const SwingLoadEstimatorParams& params, const LoadEstimatorContext& context,
                     bool fuse_encoders);
  void reset() override;
  void update(const LoadEstimatorStep& step, Measurement& m, LoadEstimate& estimate) override;
  bool retune_request(double& length, double& load_mass) const override;
  void retune_result(bool retuned) override;
  bool holds_damping_at_start() const override { return holds_at_start_; }
  bool releases_damping() const override { return releases_; }
  const char* name() const override { return fuse_encoders_ ? "imu+encoders" : "imu"; }
  /// The flown filter's swing and disturbance (the identifier acts through retunes only).
  void visit_state(StateVisitor& v) override { loop_.visit_state(v); }

  /// The filter the loop flies on, and the identifier (estimator.identify) or null.
  const SwingEstimator& filter() const { return loop_; }
  const SwingEstimator* identifier() const { return identifier_ ? &*identifier_ : nullptr; }

  /// The parts' resolve step: the filter's settings from the parameters and the context.
  static SwingEstimatorParams resolve(const SwingLoadEstimatorParams& params,
                                      const LoadEstimatorContext& context);
  /// The fields below estimator.*, in the order docs/scenarios.md lists them.
  static void fields(ParamFieldSink& sink);
  /// The check across its fields: identify_first needs this part, identify and
  /// retune_damping.
  static std::string check(const PartParams& params, const LoadEstimatorPart& chosen);

 private:
  void identify(const LoadEstimatorStep& step, const Measurement& m, bool fuse, LoadEstimate& e);
  void decide(const LoadEstimatorStep& step, LoadEstimate& e);

  SwingLoadEstimatorParams p_;
  double control_period_, gravity_;
  bool fuse_encoders_;
  bool holds_at_start_;
  SwingEstimator loop_;
  std::optional<SwingEstimator> identifier_;
  VerticalBiasEstimator vertical_;  // the accelerometer's vertical bias, for the identifier
  double identify_time_ = 0.0;      // seconds the identifier corrected L and m_L
  bool mass_followed_ = false;      // the identified mass was trusted once: followed since
  double mass_target_ = 0.0;
  bool holding_ = false;       // identify_first holds the damping now
  bool releases_ = false;      // ... and releases it in this step
  bool retune_asked_ = false;  // this step's retune_request()
  double retune_length_ = 0.0, retune_mass_ = 0.0;
};

}  // namespace slung
