#include "slung/control/flight_controller.hpp"

#include "slung/model/attitude.hpp"

namespace slung {

std::unique_ptr<Controller> make_controller(const FlightControllerConfig& c) {
  switch (c.type) {
    case ControllerType::kOpenLoop:
      return std::make_unique<OpenLoopReplay>(c.model, c.gains, c.open_loop);
    case ControllerType::kPid:
      return std::make_unique<CascadePidLaw>(c.model, c.baselines.pid);
    case ControllerType::kArduPilotSlung:
      return std::make_unique<ArduPilotSlungLaw>(c.model, c.baselines.pid,
                                                 c.baselines.ardupilot_slung);
    case ControllerType::kGeometric:
      return std::make_unique<GeometricLaw>(c.model, c.baselines.geometric);
    case ControllerType::kLqr:
      return std::make_unique<LqrLaw>(c.model, c.baselines.lqr, c.control_period);
    case ControllerType::kBackstepping:
      break;
  }
  return std::make_unique<BacksteppingLaw>(c.model, c.gains);
}

namespace {
// what the damping generator starts with: the configured damping, or mode none while
// estimator.identify_first holds it
bool holds_damping(const FlightControllerConfig& c) {
  return c.estimator.identify_first > 0.0 && c.estimator.source != LoadAngleSource::kEncoders &&
         c.estimator.filter.identify && c.estimator.retune_damping;
}
SwingDampingParams held_damping(const FlightControllerConfig& c) {
  SwingDampingParams p = c.damping;
  if (holds_damping(c)) p.mode = DampingMode{};
  return p;
}
}  // namespace

FlightController::FlightController(const FlightControllerConfig& config)
    : FlightController(config, make_controller(config)) {}

FlightController::FlightController(const FlightControllerConfig& config,
                                   std::unique_ptr<Controller> controller)
    : config_(config),
      reference_(config_.reference),
      route_(config_.route),
      controller_(controller ? std::move(controller) : make_controller(config_)),
      damping_(held_damping(config_), config_.control_period),
      held_mode_(config_.damping.mode) {
  if (config_.estimator.source != LoadAngleSource::kEncoders) {
    SwingEstimatorParams loop = config_.estimator.filter;
    // the loop's filter reads body x and y only: body z against the commanded thrust is off
    // by the motors' lag whenever the thrust moves (the damping moves it all the time), and
    // that error, fed to the angles, was measured to make the damped loop swing
    loop.identify = false;
    loop.use_thrust = false;
    estimator_.emplace(loop);
    if (config_.estimator.filter.identify) {
      SwingEstimatorParams id = config_.estimator.filter;
      id.bias_walk = config_.estimator.identify_bias_walk;
      identifier_.emplace(id);
    }
  }
  reset();
}

void FlightController::reset() {
  const LoadAngles& load = config_.initial_load;
  reference_.reset(config_.initial_position_N);
  damping_.restore_tuning();  // as configured, however it was retuned in flight
  damping_.reset(reference_.sample(), load.phi, load.theta);
  route_.reset();
  retunes_ = 0;
  identify_time_ = 0.0;
  held_mode_ = config_.damping.mode;
  damping_held_ = holds_damping(config_);  // the generator's reset() started it in mode none
  flight_time_ = 0.0;
  previous_thrust_N_ = 0.0;
  mass_followed_ = false;
  mass_target_ = config_.model.load.mass;
  if (estimator_) estimator_->reset();  // it knows nothing of the initial swing
  if (identifier_) identifier_->reset();
  vertical_.reset();
  ControllerInput initial;
  initial.eta << config_.initial_position_N, load.phi, load.theta;
  initial.nu << Vec3::Zero(), load.phi_dot, load.theta_dot;
  controller_->start(initial);
  command_ = FlightCommand{};
}

const FlightCommand& FlightController::update(double t, const Measurement& measured) {
  const double dt = config_.control_period;
  FlightCommand& c = command_;
  Measurement m = measured;
  estimate_load(m);
  ControllerInput in;
  in.t = t;
  in.eta << m.p_N, m.load.phi, m.load.theta;
  in.nu << m.v_N, m.load.phi_dot, m.load.theta_dot;
  if (m.payload_valid) {
    in.payload_p_N = m.payload_p_N;
    in.payload_v_N = m.payload_v_N;
  } else {
    const PlantState s = plant_state_from_angles(m.p_N, m.v_N, m.load);
    in.payload_p_N = s.p_N + config_.model.load.length * s.n_N;
    in.payload_v_N = s.v_N + config_.model.load.length * s.n_dot_N;
  }

  // guidance: route target, then the reference sample at t through the damping generator
  c.target_N = route_.update(m.p_N, dt);
  c.waypoint_index = route_.active_index();
  c.nominal = reference_.sample();
  const Vec3 snap = reference_.snap(c.nominal, c.target_N);
  damping_.set_feedback_available(m.load_valid);
  in.reference = damping_.update(c.nominal, snap, m.load.phi, m.load.theta);
  c.reference = in.reference;
  c.schedule_gain = damping_.schedule_gain();
  c.feedback_offset_N = damping_.feedback().r;

  // control and the autopilot set-point
  controller_->step(in, dt, c.control);
  c.attitude = force_to_attitude(c.control.force_N, config_.yaw, config_.attitude, config_.mapping);

  // the reference model on to the next control step
  reference_.update(c.target_N, dt);
  previous_thrust_N_ = c.attitude.thrust_force;
  flight_time_ += dt;  // the time the next step's hold is judged at
  return c;
}

void FlightController::estimate_load(Measurement& m) {
  LoadEstimate& e = command_.estimate;
  e.tuning_length = damping_.params().tuning_length;
  if (!estimator_) {
    e.load = m.load;
    e.length = config_.model.load.length;
    e.load_mass = config_.model.load.mass;
    return;
  }
  const LoadEstimatorConfig& ec = config_.estimator;
  SwingEstimator& est = *estimator_;
  const double dt = config_.control_period;
  const bool encoders = ec.source == LoadAngleSource::kImuAndEncoders && m.load_valid;
  const bool fuse = encoders && m.load_new;  // each encoder sample once
  // each IMU sample corrects once; a step without a new one predicts on the held one
  auto imu_step = [&](SwingEstimator& f, double thrust) {
    if (!m.imu_valid) return;
    if (m.imu_new)
      f.update(m.specific_force_B, m.attitude_rpy, dt, thrust);
    else
      f.predict(m.specific_force_B, m.attitude_rpy, dt);
  };
  imu_step(est, 0.0);
  if (fuse) est.correct_angles(m.load, ec.encoder_noise);
  const SwingEstimator& view = identifier_ ? *identifier_ : est;
  if (identifier_) {
    // identify the cable while the identifier's own swing (on its own cable) is large enough
    // to carry the pendulum's frequency, and the nominal reference (last step's) slower than
    // identify_speed (by default always)
    const SwingState& x = identifier_->state();  // its own swing, on its own cable
    // w^2 = g (1 + mu) / L, the swing's frequency at hover
    const double w2 = config_.model.gravity * (1.0 + x(7)) / identifier_->length();
    const double amplitude =
        std::sqrt(x.head<2>().squaredNorm() + x.segment<2>(2).squaredNorm() / w2);
    identifier_->hold_parameters(
        !(command_.nominal.dr.norm() < ec.identify_speed && amplitude > ec.identify_amplitude));
    // the vertical channel: the accelerometer's vertical bias from the GNSS/INS velocity
    if (m.imu_valid && m.imu_new) {
      const Mat3 R_NB = quaternion_zyx(m.attitude_rpy.x(), m.attitude_rpy.y(), m.attitude_rpy.z())
                            .toRotationMatrix();
      vertical_.update((R_NB * m.specific_force_B).z(), m.v_N.z(), config_.model.gravity, dt);
      identifier_->set_vertical_bias(vertical_.bias(), vertical_.bias_sigma());
    }
    // the identifier predicts the manoeuvre's change of drag from the UAV's velocity (the
    // loop's filter leaves it to its faster walk of b: with it, a few of the 200 figure-8
    // runs' angle errors rose from 3.6 to 22 deg)
    identifier_->set_velocity(m.v_N);
    imu_step(*identifier_, previous_thrust_N_);
    if (fuse) identifier_->correct_angles(m.load, ec.encoder_noise);
    e.identifying = m.imu_valid && !identifier_->parameters_held();
    if (e.identifying) identify_time_ += dt;
    e.identify_time = identify_time_;
  }
  m.load = est.angles();
  m.load_valid = m.imu_valid || encoders;
  e.load = m.load;
  e.sigma = est.angle_sigma();
  e.length = view.length();
  e.length_sigma = view.length_sigma();
  e.load_mass = view.load_mass();
  e.load_mass_sigma = view.load_mass_sigma();
  if (identifier_) {
    // the payload mass is trusted when it is known well enough and differs significantly
    // (the static tension gives it long before the swing gives the cable): it scales the
    // cable's pull the loop's filter reads, so the angles' amplitude
    const bool mass_trusted =
        e.load_mass_sigma < ec.mass_sigma * e.load_mass &&
        std::abs(e.load_mass - est.load_mass()) > ec.mass_significance * e.load_mass_sigma;
    // once trusted, the identified mass is followed from then on; the loop's filter moves
    // to it with a 1 s time constant, as a jump in the pull it expects was measured to throw
    // its angles off by up to 17 deg for a second (heavy payloads in the 200-run sweep)
    if (mass_trusted) mass_followed_ = true;
    if (mass_followed_) mass_target_ = e.load_mass;
    const double step = std::min(1.0, config_.control_period / 1.0);
    const double mass = mass_followed_ ? est.load_mass() + step * (mass_target_ - est.load_mass())
                                       : est.load_mass();
    // estimator.identify_first: the hold ends once the cable has been identified from that
    // many seconds of swing (or at its time limit); those seconds are then the trust, so the
    // cable is taken if known to identify_first_sigma (not the tighter retune_sigma, which a
    // gusty swing may never reach)
    const bool hand_over = damping_held_ && (identify_time_ >= ec.identify_first ||
                                             flight_time_ >= ec.identify_first_max);
    const double trusted = hand_over ? ec.identify_first_sigma : ec.retune_sigma;
    // the cable once trusted and different from the one flown on: the damping retunes to
    // it, and only if it did (or is not to) the loop's filter believes it, so that the two
    // never disagree
    if (e.length_sigma < trusted * e.length &&
        std::abs(e.length - est.length()) > ec.retune_threshold * est.length()) {
      const bool retuned = ec.retune_damping && damping_.retune(e.length, mass);
      if (retuned) ++retunes_;
      if (retuned || !ec.retune_damping) est.set_model(e.length, mass);
    } else if (mass_followed_ && std::abs(mass - est.load_mass()) > 1e-6 * mass) {
      est.set_model(est.length(), mass);
    }
    if (hand_over) {
      damping_.set_mode(held_mode_);  // blended in over damping.switch_time
      damping_held_ = false;
    }
  }
  e.tuning_length = damping_.params().tuning_length;
  e.retunes = retunes_;
  e.damping_held = damping_held_;
}

void FlightController::set_damping_mode(const DampingMode& mode) {
  if (damping_held_)
    held_mode_ = mode;
  else
    damping_.set_mode(mode);
}

}  // namespace slung
