#pragma once
// The controller role: every position controller turns the measured state and the
// reference into the force F_N that the Appendix A mapping turns into an attitude set-point.
// A step never throws, never allocates and never writes a non-finite number; bad input
// holds the last valid force and says why (ControlStatus). Controllers are registered by
// name (controller.type); each part keeps its parameters, fields and factory beside its
// class (controllers.cpp has the registration lines).

#include <cstdint>
#include <functional>
#include <memory>
#include <string>
#include <vector>

#include "slung/core/loop_state.hpp"
#include "slung/core/part_params.hpp"
#include "slung/core/types.hpp"
#include "slung/guidance/reference_model.hpp"
#include "slung/model/params.hpp"

namespace slung {

enum class ControlStatus : std::uint8_t {
  kOk = 0,
  kForceLimited,      ///< |F| was scaled to force_limit
  kInvalidInput,      ///< a non-finite state or reference; output held, state not advanced
  kInvalidTimeStep,   ///< dt not finite or not in (0, 1] s; output held, state not advanced
  kNumericalFailure,  ///< the law produced a non-finite value; output held, state not advanced
};
const char* to_string(ControlStatus status);

/// What the controller measures each step (the paper's full state) and the reference.
struct ControllerInput {
  Vec5 eta = Vec5::Zero();  ///< [p_N [m], phi_L [rad], theta_L [rad]]
  Vec5 nu = Vec5::Zero();   ///< [v_N [m/s], dphi_L [rad/s], dtheta_L [rad/s]]
  ReferenceSample reference;
  double t = 0.0;  ///< time of the step [s] (used by time-dependent laws, e.g. a replay)
  Vec3 payload_p_N = Vec3::Zero();  ///< payload position [m] (Measurement::payload_p_N)
  Vec3 payload_v_N = Vec3::Zero();  ///< payload velocity [m/s]
};

struct ControllerOutput {
  Vec3 force_N = Vec3::Zero();          ///< F, inertial control force [N]
  Vec3 wind_estimate_N = Vec3::Zero();  ///< w_hat [N] (after this step)
  Vec2 alpha45 = Vec2::Zero();          ///< alpha_4:5 [rad/s] (after this step)
  Vec3 position_error = Vec3::Zero();   ///< z1 [m]
  Vec5 velocity_error = Vec5::Zero();   ///< z2
  ControlStatus status = ControlStatus::kOk;
};

class Controller {
 public:
  virtual ~Controller() = default;
  /// Start from the state at t = 0 (input.eta, input.nu) at rest on its reference.
  virtual void start(const ControllerInput& initial) = 0;
  /// One control step of length dt [s] at time input.t.
  virtual ControlStatus step(const ControllerInput& input, double dt, ControllerOutput& output) = 0;
  /// Lower-case name, as in controller.type.
  virtual const char* name() const = 0;
  /// The state a step carries to the next (integrators, estimates, filtered differences),
  /// for the loop analysis (core/loop_state.hpp); none by default.
  virtual void visit_state(StateVisitor& visitor) { (void)visitor; }
  /// A copy of this controller in its current state (allocates). The loop analysis needs
  /// it; a controller that cannot be copied returns null and is not analyzed.
  virtual std::unique_ptr<Controller> clone() const { return nullptr; }
  /// The period [s] of anything the controller samples slower than the control rate (the
  /// loop analysis maps the loop over a whole number of them); 0: none.
  virtual double sample_period() const { return 0.0; }
  /// Whether the step reads ControllerInput::payload_p_N / payload_v_N (the loop analysis
  /// then counts a payload receiver's sampling in its period); false by default.
  virtual bool reads_payload() const { return false; }
};

/// clone() by the copy constructor: `class MyLaw final : public CopyableController<MyLaw>`.
template <typename Derived>
class CopyableController : public Controller {
 public:
  std::unique_ptr<Controller> clone() const override {
    return std::make_unique<Derived>(static_cast<const Derived&>(*this));
  }
};

struct FlightControllerConfig;  // control/flight_controller.hpp

/// A registered controller: its name, its fields and its factory.
struct ControllerPart {
  std::string name;         ///< controller.type
  std::string description;  ///< one line, for controller.type's documentation
  bool feedback = true;     ///< false: not a feedback controller (open_loop: not compared)
  /// its fields below controller.* ("pid.pos_p_xy"); parts that share a parameter struct
  /// list them under one part only
  void (*fields)(ParamFieldSink& sink) = nullptr;
  /// builds the part from the controller's configuration (its model, control period and
  /// FlightControllerConfig::params; allocates, call outside the loop)
  std::function<std::unique_ptr<Controller>(const FlightControllerConfig& config)> make;
};

/// A feedback controller's part from its name, description, fields and factory.
inline ControllerPart feedback_part(
    std::string name, std::string description, void (*fields)(ParamFieldSink&),
    std::function<std::unique_ptr<Controller>(const FlightControllerConfig&)> make) {
  return ControllerPart{.name = std::move(name),
                        .description = std::move(description),
                        .feedback = true,
                        .fields = fields,
                        .make = std::move(make)};
}

/// The registered controllers, the built-in ones first, in controller.type's order.
const std::vector<ControllerPart>& controller_parts();
/// Register another controller (before scenarios are loaded; not thread-safe against
/// loading). Throws std::invalid_argument for an empty or taken name or no factory.
void register_controller(ControllerPart part);
/// The part of a name, or null.
const ControllerPart* find_controller(const std::string& name);
/// Bumped by each registration (the io layer's field registry follows it).
std::size_t controller_generation();

}  // namespace slung
