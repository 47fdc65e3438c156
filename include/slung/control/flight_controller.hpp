#pragma once
// What runs on the companion computer (paper Fig. 16): the waypoint route, the reference
// model (53)-(58), the swing-damping generator of Fig. 14, a position controller (Theorem 1
// or another behind the Controller interface) and the force-to-attitude mapping of
// Appendix A. It takes a Measurement and returns a FlightCommand, advancing itself by one
// control period per update(); it knows nothing of the plant, so the simulator and the
// flight bridge fly the same code.

#include <cstddef>
#include <memory>
#include <optional>
#include <string>

#include "slung/control/backstepping.hpp"
#include "slung/control/controller.hpp"
#include "slung/control/controllers.hpp"
#include "slung/control/force_to_attitude.hpp"
#include "slung/estimation/load_estimator.hpp"
#include "slung/estimation/measurement.hpp"
#include "slung/guidance/reference_model.hpp"
#include "slung/guidance/route.hpp"
#include "slung/shaping/swing_damping.hpp"

namespace slung {

/// The controller's slice of a resolved configuration (every value concrete).
struct FlightControllerConfig {
  SlungParams model;  ///< the vehicle and load the controller believes
  BacksteppingGains gains;
  std::string type = "backstepping";  ///< controller.type: a registered ControllerPart
  /// the controllers' parameters by part (controller.pid.*, ..., the open-loop history)
  PartParams params;
  ReferenceModelParams reference;
  RouteParams route{{Vec3(20.0, 0.0, -10.0)}};
  SwingDampingParams damping;  ///< tuned (no "auto" left)
  AttitudeLimits attitude;     ///< hover_force = (m_c + m_L) g of the model
  AttitudeMapping mapping = AttitudeMapping::kExact;
  double yaw = 0.0;                           ///< psi_d [rad], held constant
  double control_period = 0.02;               ///< [s]
  Vec3 initial_position_N = Vec3(0, 0, -10);  ///< where the reference starts [m]
  LoadAngles initial_load;                    ///< the swing at t = 0
  /// where the load angles come from (estimator.type: a registered LoadEstimator part) and
  /// the parts' parameters (docs/estimation.md)
  LoadEstimatorConfig estimator;
};

/// One control step's output: the reference and damping it used, the force and the
/// autopilot set-point.
struct FlightCommand {
  Vec3 target_N = Vec3::Zero();  ///< active waypoint [m]
  std::size_t waypoint_index = 0;
  ReferenceSample nominal;                ///< the reference model's output, before swing damping
  ReferenceSample reference;              ///< r, dr, ddr, dddr given to the controller
  double schedule_gain = 1.0;             ///< S(p_k) of the swing-damping generator
  Vec3 feedback_offset_N = Vec3::Zero();  ///< xi_D position part [m] (before S)
  ControllerOutput control;               ///< F, w_hat, alpha_4:5, errors, status
  AttitudeSetpoint attitude;              ///< Appendix A set-point for F
  LoadEstimate estimate;                  ///< the load angles used, and the estimator's view
};

/// The controller a configuration names (allocates; call outside the loop);
/// std::invalid_argument for a type that is not registered.
std::unique_ptr<Controller> make_controller(const FlightControllerConfig& config);

class FlightController {
 public:
  explicit FlightController(const FlightControllerConfig& config);
  /// With a controller of the caller's own (config.type is then ignored).
  FlightController(const FlightControllerConfig& config, std::unique_ptr<Controller> controller);
  FlightController(const FlightController&) = delete;
  FlightController& operator=(const FlightController&) = delete;

  /// Start at rest at the initial position, with the initial swing.
  void reset();
  /// The command for time t [s] from a measurement; then the reference model advances to
  /// t + control_period. Never allocates, throws or returns a non-finite number.
  const FlightCommand& update(double t, const Measurement& measurement);

  const FlightCommand& command() const { return command_; }
  const FlightControllerConfig& config() const { return config_; }
  const WaypointRoute& route() const { return route_; }
  const SwingDampingGenerator& damping() const { return damping_; }
  const Controller& controller() const { return *controller_; }
  /// The load estimator the configuration names (estimator.type).
  const LoadEstimator& load_estimator() const { return *estimator_; }
  /// Change the swing-damping mode in flight (blended over damping.switch_time). While
  /// estimator.identify_first holds the damping off, the mode it hands over to.
  void set_damping_mode(const DampingMode& mode);

  /// Fly the reference r(t) = start + velocity (t - t0), dr = velocity, from the next update()
  /// on, in place of the route and the reference model (the loop analysis linearizes the
  /// loop on such a leg; the damping generator still shapes and feeds back).
  void fly_reference(const Vec3& start_N, const Vec3& velocity_N, double t0);
  /// Scale the swing damping's feedback (SwingDampingGenerator::scale_feedback).
  void scale_feedback(double k) { damping_.scale_feedback(k); }
  /// The swing damping's G_d and tau_d at once (SwingDampingGenerator::set_feedback).
  bool set_feedback(double gain, double delay) { return damping_.set_feedback(gain, delay); }
  /// The state a step carries to the next through the loop (core/loop_state.hpp): the
  /// thrust the IMU's step was flown with, the damping's feedback history, the estimator's
  /// and the controller's states.
  void visit_state(StateVisitor& v);
  /// A copy in the current state (allocates), or null if the controller or the estimator
  /// cannot be copied (their clone()).
  std::unique_ptr<FlightController> copy() const;

 private:
  FlightController(const FlightController& other, std::unique_ptr<Controller> controller,
                   std::unique_ptr<LoadEstimator> estimator);
  // the load angles the step uses (the estimator's, which then replace them in m); fills
  // command_.estimate and retunes the damping when the estimator asks
  void estimate_load(Measurement& m);

  FlightControllerConfig config_;
  ReferenceModel reference_;
  WaypointRoute route_;
  std::unique_ptr<Controller> controller_;
  std::unique_ptr<LoadEstimator> estimator_;
  SwingDampingGenerator damping_;
  double previous_thrust_ = 0.0;  // the thrust commanded over the step the IMU measured
  std::size_t retunes_ = 0;
  // the estimator holds the damping off (mode none) until it releases it, then this mode
  DampingMode held_mode_;
  bool damping_held_ = false;
  double flight_time_ = 0.0;  // since reset() [s]
  FlightCommand command_;
  // fly_reference()'s leg, when set
  bool fixed_leg_ = false;
  Vec3 leg_start_N_ = Vec3::Zero(), leg_velocity_N_ = Vec3::Zero();
  double leg_t0_ = 0.0;
};

}  // namespace slung
