#include "slung/control/flight_controller.hpp"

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

FlightController::FlightController(const FlightControllerConfig& config)
    : FlightController(config, make_controller(config)) {}

FlightController::FlightController(const FlightControllerConfig& config,
                                   std::unique_ptr<Controller> controller)
    : config_(config),
      reference_(config_.reference),
      route_(config_.route),
      controller_(controller ? std::move(controller) : make_controller(config_)),
      damping_(config_.damping, config_.control_period) {
  reset();
}

void FlightController::reset() {
  const LoadAngles& load = config_.initial_load;
  reference_.reset(config_.initial_position_N);
  damping_.reset(reference_.sample(), load.phi, load.theta);
  route_.reset();
  ControllerInput initial;
  initial.eta << config_.initial_position_N, load.phi, load.theta;
  initial.nu << Vec3::Zero(), load.phi_dot, load.theta_dot;
  controller_->start(initial);
  command_ = FlightCommand{};
}

const FlightCommand& FlightController::update(double t, const Measurement& m) {
  const double dt = config_.control_period;
  FlightCommand& c = command_;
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
  return c;
}

}  // namespace slung
