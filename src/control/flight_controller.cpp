#include "slung/control/flight_controller.hpp"

#include <stdexcept>

#include "slung/model/attitude.hpp"

namespace slung {

std::unique_ptr<Controller> make_controller(const FlightControllerConfig& c) {
  const ControllerPart* part = find_controller(c.type);
  if (!part) throw std::invalid_argument("controller.type = " + c.type + " is not registered");
  return part->make(c);
}

namespace {
// the estimator believes the controller's own model and period (one source for both)
FlightControllerConfig with_own_model(FlightControllerConfig c) {
  c.estimator.context.model = c.model;
  c.estimator.context.control_period = c.control_period;
  return c;
}

// what the damping generator starts with: the configured damping, or mode none while the
// estimator holds it (it identifies the cable first)
SwingDampingParams held_damping(const SwingDampingParams& configured,
                                const LoadEstimator& estimator) {
  SwingDampingParams p = configured;
  if (estimator.holds_damping_at_start()) p.mode = DampingMode{};
  return p;
}
}  // namespace

FlightController::FlightController(const FlightControllerConfig& config)
    : FlightController(config, make_controller(config)) {}

FlightController::FlightController(const FlightControllerConfig& config,
                                   std::unique_ptr<Controller> controller)
    : config_(with_own_model(config)),
      reference_(config_.reference),
      route_(config_.route),
      controller_(controller ? std::move(controller) : make_controller(config_)),
      estimator_(make_load_estimator(config_.estimator)),
      damping_(held_damping(config_.damping, *estimator_), config_.control_period),
      held_mode_(config_.damping.mode) {
  reset();
}

void FlightController::reset() {
  const LoadAngles& load = config_.initial_load;
  reference_.reset(config_.initial_position_N);
  damping_.restore_tuning();  // as configured, however it was retuned in flight
  damping_.reset(reference_.sample(), load.phi, load.theta);
  estimator_->reset();
  held_mode_ = config_.damping.mode;
  damping_held_ = estimator_->holds_damping_at_start();  // the generator started in mode none
  route_.reset();
  retunes_ = 0;
  flight_time_ = 0.0;
  previous_thrust_ = 0.0;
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
  Vec3 snap = Vec3::Zero();
  if (fixed_leg_) {
    c.nominal = ReferenceSample{};
    c.nominal.r = leg_start_N_ + leg_velocity_N_ * (t - leg_t0_);
    c.nominal.dr = leg_velocity_N_;
    c.target_N = c.nominal.r;
    c.waypoint_index = 0;
  } else {
    c.target_N = route_.update(m.p_N, dt);
    c.waypoint_index = route_.active_index();
    c.nominal = reference_.sample();
    snap = reference_.snap(c.nominal, c.target_N);
  }
  damping_.set_feedback_available(m.load_valid);
  in.reference = damping_.update(c.nominal, snap, m.load.phi, m.load.theta);
  c.reference = in.reference;
  c.schedule_gain = damping_.schedule_gain();
  c.feedback_offset_N = damping_.feedback().r;

  // control and the autopilot set-point
  controller_->step(in, dt, c.control);
  c.attitude = force_to_attitude(c.control.force_N, config_.yaw, config_.attitude, config_.mapping);

  // the reference model on to the next control step
  if (!fixed_leg_) reference_.update(c.target_N, dt);
  previous_thrust_ = c.attitude.thrust_force;
  flight_time_ += dt;  // the time the next step's hold is judged at
  return c;
}

void FlightController::estimate_load(Measurement& m) {
  LoadEstimate& e = command_.estimate;
  e.tuning_length = damping_.params().tuning_length;
  LoadEstimatorStep step;
  step.dt = config_.control_period;
  step.flight_time = flight_time_;
  step.reference_speed = command_.nominal.dr.norm();  // the last step's nominal reference
  step.previous_thrust = previous_thrust_;
  estimator_->update(step, m, e);
  // an identified cable the estimator trusts: the damping retunes to it, and the estimator
  // believes it only if it did
  double length = 0.0, mass = 0.0;
  if (estimator_->retune_request(length, mass)) {
    const bool retuned = damping_.retune(length, mass);
    if (retuned) ++retunes_;
    estimator_->retune_result(retuned);
  }
  if (damping_held_ && estimator_->releases_damping()) {
    damping_.set_mode(held_mode_);  // blended in over damping.switch_time
    damping_held_ = false;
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

void FlightController::fly_reference(const Vec3& start_N, const Vec3& velocity_N, double t0) {
  fixed_leg_ = true;
  leg_start_N_ = start_N;
  leg_velocity_N_ = velocity_N;
  leg_t0_ = t0;
}

void FlightController::visit_state(StateVisitor& v) {
  v("previous_thrust", previous_thrust_);
  {
    const StateVisitor::Scope s(v, "damping.");
    damping_.visit_state(v);
  }
  {
    const StateVisitor::Scope s(v, "estimator.");
    estimator_->visit_state(v);
  }
  const StateVisitor::Scope s(v, "controller.");
  controller_->visit_state(v);
}

FlightController::FlightController(const FlightController& o,
                                   std::unique_ptr<Controller> controller,
                                   std::unique_ptr<LoadEstimator> estimator)
    : config_(o.config_),
      reference_(o.reference_),
      route_(o.route_),
      controller_(std::move(controller)),
      estimator_(std::move(estimator)),
      damping_(o.damping_),
      previous_thrust_(o.previous_thrust_),
      retunes_(o.retunes_),
      held_mode_(o.held_mode_),
      damping_held_(o.damping_held_),
      flight_time_(o.flight_time_),
      command_(o.command_),
      fixed_leg_(o.fixed_leg_),
      leg_start_N_(o.leg_start_N_),
      leg_velocity_N_(o.leg_velocity_N_),
      leg_t0_(o.leg_t0_) {}

std::unique_ptr<FlightController> FlightController::copy() const {
  std::unique_ptr<Controller> c = controller_->clone();
  std::unique_ptr<LoadEstimator> e = estimator_->clone();
  if (!c || !e) return nullptr;
  return std::unique_ptr<FlightController>(new FlightController(*this, std::move(c), std::move(e)));
}

}  // namespace slung
