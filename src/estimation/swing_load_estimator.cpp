#include "slung/estimation/swing_load_estimator.hpp"

#include <algorithm>
#include <cmath>

#include "slung/core/number_text.hpp"
#include "slung/model/attitude.hpp"

namespace slung {

SwingEstimatorParams SwingLoadEstimator::resolve(const SwingLoadEstimatorParams& params,
                                                 const LoadEstimatorContext& c) {
  // the filter believes the controller's model of the load (controller.model.*)
  SwingEstimatorParams e = params.filter;
  e.load_length = c.model.load.length;
  e.load_mass = c.model.load.mass;
  e.vehicle_mass = c.model.vehicle.mass;
  e.gravity = c.model.gravity;
  e.drag_area = c.drag_area;
  e.load_drag_area = c.load_drag_area;
  e.air_density = c.air_density;
  return e;
}

namespace {
// the loop's filter reads body x and y only: body z against the commanded thrust is off by
// the motors' lag whenever the thrust moves (the damping moves it all the time), and that
// error, fed to the angles, was measured to make the damped loop swing
SwingEstimatorParams loop_filter(SwingEstimatorParams p) {
  p.identify = false;
  p.use_thrust = false;
  return p;
}
}  // namespace

SwingLoadEstimator::SwingLoadEstimator(const SwingLoadEstimatorParams& params,
                                       const LoadEstimatorContext& context, bool fuse_encoders)
    : p_(params),
      control_period_(context.control_period),
      gravity_(context.model.gravity),
      fuse_encoders_(fuse_encoders),
      holds_at_start_(params.identify_first > 0.0 && params.filter.identify &&
                      params.retune_damping),
      loop_(loop_filter(resolve(params, context))) {
  if (params.filter.identify) {
    SwingEstimatorParams id = resolve(params, context);
    id.bias_walk = params.identify_bias_walk;
    identifier_.emplace(id);
  }
  mass_target_ = context.model.load.mass;
  reset();
}

void SwingLoadEstimator::reset() {
  loop_.reset();  // it knows nothing of the initial swing
  if (identifier_) identifier_->reset();
  vertical_.reset();
  identify_time_ = 0.0;
  mass_followed_ = false;
  mass_target_ = loop_.params().load_mass;
  holding_ = holds_at_start_;
  releases_ = false;
  retune_asked_ = false;
}

void SwingLoadEstimator::update(const LoadEstimatorStep& step, Measurement& m, LoadEstimate& e) {
  releases_ = false;
  retune_asked_ = false;
  const bool encoders = fuse_encoders_ && m.load_valid;
  const bool fuse = encoders && m.load_new;  // each encoder sample once
  // each IMU sample corrects once; a step without a new one predicts on the held one
  if (m.imu_valid) {
    if (m.imu_new)
      loop_.update(m.specific_force_B, m.attitude_rpy, step.dt, 0.0);
    else
      loop_.predict(m.specific_force_B, m.attitude_rpy, step.dt);
  }
  if (fuse) loop_.correct_angles(m.load, p_.encoder_noise);
  if (identifier_) identify(step, m, fuse, e);
  const SwingEstimator& view = identifier_ ? *identifier_ : loop_;
  m.load = loop_.angles();
  m.load_valid = m.imu_valid || encoders;
  e.load = m.load;
  e.sigma = loop_.angle_sigma();
  e.length = view.length();
  e.length_sigma = view.length_sigma();
  e.load_mass = view.load_mass();
  e.load_mass_sigma = view.load_mass_sigma();
  e.restarts = loop_.restarts() + (identifier_ ? identifier_->restarts() : 0);
  if (identifier_) decide(step, e);
}

// the identifier's step: identify the cable while its own swing (on its own cable) is large
// enough to carry the pendulum's frequency, and the nominal reference (last step's) slower
// than identify_speed (by default always)
void SwingLoadEstimator::identify(const LoadEstimatorStep& step, const Measurement& m, bool fuse,
                                  LoadEstimate& e) {
  SwingEstimator& id = *identifier_;
  const SwingState& x = id.state();
  const double w2 = coupled_pendulum_frequency_squared(gravity_, id.length(), x(7));
  const double amplitude =
      std::sqrt(x.head<2>().squaredNorm() + x.segment<2>(2).squaredNorm() / w2);
  id.hold_parameters(
      !(step.reference_speed < p_.identify_speed && amplitude > p_.identify_amplitude));
  // the vertical channel: the accelerometer's vertical bias from the GNSS/INS velocity
  if (m.imu_valid && m.imu_new) {
    const Mat3 R_NB = quaternion_zyx(m.attitude_rpy.x(), m.attitude_rpy.y(), m.attitude_rpy.z())
                          .toRotationMatrix();
    vertical_.update((R_NB * m.specific_force_B).z(), m.v_N.z(), gravity_, step.dt);
    id.set_vertical_bias(vertical_.bias(), vertical_.bias_sigma());
  }
  // the identifier predicts the manoeuvre's change of drag from the UAV's velocity (the
  // loop's filter leaves it to its faster walk of b)
  id.set_velocity(m.v_N);
  if (m.imu_valid) {
    if (m.imu_new)
      id.update(m.specific_force_B, m.attitude_rpy, step.dt, step.previous_thrust);
    else
      id.predict(m.specific_force_B, m.attitude_rpy, step.dt);
  }
  if (fuse) id.correct_angles(m.load, p_.encoder_noise);
  e.identifying = m.imu_valid && !id.parameters_held();
  if (e.identifying) identify_time_ += step.dt;
  e.identify_time = identify_time_;
}

// what the identified cable and payload change: the loop's filter's model, and a retune of
// the damping asked of the flight controller
void SwingLoadEstimator::decide(const LoadEstimatorStep& step, LoadEstimate& e) {
  // the payload mass is trusted when it is known well enough and differs significantly (the
  // static tension gives it long before the swing gives the cable): it scales the cable's
  // pull the loop's filter reads, so the angles' amplitude
  const bool mass_trusted =
      e.load_mass_sigma < p_.mass_sigma * e.load_mass &&
      std::abs(e.load_mass - loop_.load_mass()) > p_.mass_significance * e.load_mass_sigma;
  // once trusted, the identified mass is followed from then on; the loop's filter moves to
  // it with a 1 s time constant, as a jump in the pull it expects was measured to throw its
  // angles off by up to 17 deg for a second
  if (mass_trusted) mass_followed_ = true;
  if (mass_followed_) mass_target_ = e.load_mass;
  const double rate = std::min(1.0, control_period_ / 1.0);
  const double mass = mass_followed_ ? loop_.load_mass() + rate * (mass_target_ - loop_.load_mass())
                                     : loop_.load_mass();
  // identify_first: the hold ends once the cable has been identified from that many seconds
  // of swing (or at its time limit); those seconds are then the trust, so the cable is taken
  // if known to identify_first_sigma (not the tighter retune_sigma, which a gusty swing may
  // never reach)
  const bool hand_over = holding_ && (identify_time_ >= p_.identify_first ||
                                      step.flight_time >= p_.identify_first_max);
  const double trusted = hand_over ? p_.identify_first_sigma : p_.retune_sigma;
  // the cable once trusted and different from the one flown on: the damping retunes to it,
  // and only if it did (or is not to) the loop's filter believes it, so that the two never
  // disagree
  if (e.length_sigma < trusted * e.length &&
      std::abs(e.length - loop_.length()) > p_.retune_threshold * loop_.length()) {
    if (p_.retune_damping) {
      retune_asked_ = true;
      retune_length_ = e.length;
      retune_mass_ = mass;
    } else {
      loop_.set_model(e.length, mass);
    }
  } else if (mass_followed_ && std::abs(mass - loop_.load_mass()) > 1e-6 * mass) {
    loop_.set_model(loop_.length(), mass);
  }
  if (hand_over) {
    releases_ = true;
    holding_ = false;
  }
}

bool SwingLoadEstimator::retune_request(double& length, double& load_mass) const {
  if (!retune_asked_) return false;
  length = retune_length_;
  load_mass = retune_mass_;
  return true;
}

void SwingLoadEstimator::retune_result(bool retuned) {
  if (retune_asked_ && retuned) loop_.set_model(retune_length_, retune_mass_);
  retune_asked_ = false;
}

std::string SwingLoadEstimator::check(const PartParams& params, const LoadEstimatorPart& chosen) {
  const auto p = params.value<SwingLoadEstimatorParams>(kSwingEstimatorKey);
  if (p.identify_first > 0.0 &&
      !(chosen.fields == &SwingLoadEstimator::fields && p.filter.identify && p.retune_damping)) {
    return "estimator.identify_first = " + number_text(p.identify_first) +
           " holds the damping until the cable is identified: it needs estimator.type = imu or "
           "imu+encoders, estimator.identify = true and estimator.retune_damping = true";
  }
  return {};
}

void SwingLoadEstimator::fields(ParamFieldSink& f) {
  using P = SwingLoadEstimatorParams;
#define SLUNG_SWING(member) \
  [](PartParams & pp) -> auto& { return pp.get<P>(kSwingEstimatorKey).member; }
  f.flag("identify",
         "Swing estimator: identify the cable length and the payload mass in flight (from the "
         "swing's frequency and the static tension), starting from controller.model",
         SLUNG_SWING(filter.identify));
  f.flag("retune_damping",
         "Retune the input shaper and the delayed feedback to the identified cable (with "
         "estimator.identify)",
         SLUNG_SWING(retune_damping));
  f.flag("use_thrust",
         "Swing estimator: read the accelerometer's body z against the commanded thrust (the "
         "payload mass from the static tension; needs a calibrated thrust map)",
         SLUNG_SWING(filter.use_thrust));
  f.number("swing_noise", "1/s^2/sqrt(Hz)", non_negative_range(),
           "Swing estimator: process noise on the cable direction's acceleration",
           SLUNG_SWING(filter.swing_noise));
  f.number("bias_walk", "m/s^2/sqrt(s)", non_negative_range(),
           "Swing estimator: random walk of the disturbance on the UAV (gusts on its drag, the "
           "accelerometer's bias)",
           SLUNG_SWING(filter.bias_walk));
  f.number("accel_noise", "m/s^2", positive_range(),
           "Swing estimator: the accelerometer noise per sample it assumes",
           SLUNG_SWING(filter.accel_noise));
  f.flag("adaptive_noise",
         "Swing estimator: adapt accel_noise to the innovations (covariance matching over "
         "adaptive_time; docs/estimation.md)",
         SLUNG_SWING(filter.adaptive_noise));
  f.number("adaptive_time", "s", positive_range(),
           "Swing estimator: time constant of the adapted accelerometer noise",
           SLUNG_SWING(filter.adaptive_time));
  f.number("thrust_noise", "m/s^2", positive_range(),
           "Swing estimator: 1-sigma of body z against thrust / m_c (vertical gusts, motor lag)",
           SLUNG_SWING(filter.thrust_noise));
  f.number("thrust_map_error", "-", non_negative_range(),
           "Swing estimator: 1-sigma of the thrust map's error, a fraction of the thrust "
           "(counted in the identified payload mass's spread)",
           SLUNG_SWING(filter.thrust_map_error));
  f.number("accel_bias", "m/s^2", non_negative_range(),
           "Swing estimator: 1-sigma of the accelerometer's z bias it cannot separate from the "
           "payload's weight (counted in the identified mass's spread)",
           SLUNG_SWING(filter.accel_bias));
  f.number("encoder_noise", "rad", positive_range(),
           "Swing estimator: 1-sigma of the encoder angles it fuses (imu+encoders)",
           SLUNG_SWING(encoder_noise));
  f.number("identify_speed", "m/s",
           ParamRange{0.0, std::numeric_limits<double>::infinity(), false, true, true},
           "Swing estimator: identify L and m_L only while the nominal reference is slower "
           "than this (inf: always)",
           SLUNG_SWING(identify_speed));
  f.number("identify_amplitude", "rad", non_negative_range(),
           "Swing estimator: identify L and m_L only while the swing's amplitude exceeds this",
           SLUNG_SWING(identify_amplitude));
  f.number("identify_bias_walk", "m/s^2/sqrt(s)", non_negative_range(),
           "Swing estimator: the identifier's random walk of the disturbance on the UAV "
           "(slower than estimator.bias_walk, so that the wind cannot take up the swing's pull)",
           SLUNG_SWING(identify_bias_walk));
  f.number("identify_first", "s", non_negative_range(),
           "Swing estimator: hold the damping off until the cable has been identified from "
           "this many seconds of swing, then retune it and blend it in (0: off; needs "
           "estimator.identify)",
           SLUNG_SWING(identify_first));
  f.number("identify_first_max", "s", positive_range(),
           "Swing estimator: the longest flight time estimator.identify_first holds the "
           "damping off",
           SLUNG_SWING(identify_first_max));
  f.number("identify_first_sigma", "-", ParamRange{0.0, 1.0, true, false},
           "Swing estimator: at the end of estimator.identify_first the identified cable is "
           "taken only when its 1-sigma is under this fraction of it",
           SLUNG_SWING(identify_first_sigma));
  f.number("parameter_walk", "1/sqrt(s)", non_negative_range(),
           "Swing estimator: random walk of the identified L and m_L, a fraction of the "
           "configured values per sqrt(s)",
           SLUNG_SWING(filter.parameter_walk));
#undef SLUNG_SWING
}

}  // namespace slung
