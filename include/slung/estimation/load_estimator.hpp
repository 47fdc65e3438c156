#pragma once
// The load-estimator role: where the flight controller's load angles come from. A part turns
// each control step's Measurement into the angles and rates the controller and the damping
// fly on (the encoders' own, or an estimate from the IMU), and reports what it holds of the
// cable and the payload. Parts are registered by name (estimator.type); each keeps its
// parameters, fields, resolve step and factory beside its class.
//
// A step never allocates, never throws and never writes a non-finite angle.

#include <cstddef>
#include <functional>
#include <memory>
#include <string>
#include <vector>

#include "slung/core/loop_state.hpp"
#include "slung/core/part_params.hpp"
#include "slung/estimation/measurement.hpp"
#include "slung/model/params.hpp"

namespace slung {

/// The load as the controller and the damping used it in a step.
struct LoadEstimate {
  LoadAngles load;               ///< the angles and rates used (the estimate, or the encoders')
  Vec2 sigma = Vec2::Zero();     ///< 1-sigma of phi_L, theta_L [rad] (0: the encoders alone)
  double length = 0.0;           ///< cable length the estimator holds [m] (the configured one
                                 ///< unless it identifies it)
  double length_sigma = 0.0;     ///< its 1-sigma [m]
  double load_mass = 0.0;        ///< payload mass the estimator holds [kg]
  double load_mass_sigma = 0.0;  ///< its 1-sigma [kg]
  double tuning_length = 0.0;    ///< cable length the damping is tuned for now [m]
  bool identifying = false;      ///< the estimator corrected L and m_L in this step
  double identify_time = 0.0;    ///< seconds of swing L was identified from so far [s]
  std::size_t retunes = 0;       ///< damping retunes so far
  std::size_t restarts = 0;      ///< the estimator's restarts so far (SwingEstimator::restarts)
  /// the damping is held off (mode none) while the estimator identifies the cable
  bool damping_held = false;
};

/// What a step gives the estimator besides the measurement.
struct LoadEstimatorStep {
  double dt = 0.02;              ///< the control period [s]
  double flight_time = 0.0;      ///< since the flight controller's reset() [s]
  double reference_speed = 0.0;  ///< |dr| of the last step's nominal reference [m/s]
  double previous_thrust = 0.0;  ///< thrust commanded over the step the IMU measured [N]
};

/// What the estimator believes of the vehicle and the air (controller.model.* and the wind's
/// drag, resolved): a part's resolve step turns its parameters and this into its settings.
struct LoadEstimatorContext {
  SlungParams model;             ///< the vehicle and load the controller believes
  double drag_area = 0.0;        ///< the UAV's Cd A the estimator models [m^2]
  double load_drag_area = 0.0;   ///< the load's [m^2]
  double air_density = 1.225;    ///< [kg/m^3]
  double control_period = 0.02;  ///< [s]
};

class LoadEstimator {
 public:
  virtual ~LoadEstimator() = default;
  /// Start again (the flight controller's reset()).
  virtual void reset() = 0;
  /// One control step: replace m.load and m.load_valid with what the step flies on, and fill
  /// the estimate's load, sigma, length, mass and identification fields.
  virtual void update(const LoadEstimatorStep& step, Measurement& m, LoadEstimate& estimate) = 0;
  /// After update(): a cable [m] and payload [kg] identified and trusted in this step that the
  /// damping should be retuned to (false: none asked).
  virtual bool retune_request(double& length, double& load_mass) const {
    (void)length;
    (void)load_mass;
    return false;
  }
  /// The damping's answer to retune_request(): retuned or not.
  virtual void retune_result(bool retuned) { (void)retuned; }
  /// The damping is to be held off from the start (identify first)...
  virtual bool holds_damping_at_start() const { return false; }
  /// ... and is released in this step (after update()).
  virtual bool releases_damping() const { return false; }
  /// estimator.type's name.
  virtual const char* name() const = 0;
  /// The filter's state a step carries to the next (the swing's, not the slow parameters it
  /// identifies), for the loop analysis (core/loop_state.hpp); none by default.
  virtual void visit_state(StateVisitor& visitor) { (void)visitor; }
  /// A copy in its current state (allocates); null: cannot be copied, not analyzed.
  virtual std::unique_ptr<LoadEstimator> clone() const { return nullptr; }
};

/// clone() by the copy constructor: `class MyFilter final : public
/// CopyableLoadEstimator<MyFilter>`.
template <typename Derived>
class CopyableLoadEstimator : public LoadEstimator {
 public:
  std::unique_ptr<LoadEstimator> clone() const override {
    return std::make_unique<Derived>(static_cast<const Derived&>(*this));
  }
};

/// A registered load estimator: its name, what it needs, its fields and its factory.
struct LoadEstimatorPart {
  std::string name;         ///< estimator.type
  std::string description;  ///< one line, for estimator.type's documentation
  bool needs_imu = false;   ///< reads Measurement::specific_force_B and attitude_rpy
  /// cannot fly without Measurement::load (a payload sensor's angles); one that fuses them
  /// when they deliver does not need them
  bool needs_load_angles = false;
  /// its fields below estimator.* (parts that share a parameter struct share this function,
  /// and its fields are listed once)
  void (*fields)(ParamFieldSink& sink) = nullptr;
  /// a check across its fields, run for every registered part whatever the chosen one
  /// (`chosen`), so that a field set for a part not flown is refused: "" or a one-line
  /// message naming the fields
  std::function<std::string(const PartParams& params, const LoadEstimatorPart& chosen)> check;
  /// builds the part (allocates; call outside the loop)
  std::function<std::unique_ptr<LoadEstimator>(const PartParams& params,
                                               const LoadEstimatorContext& context)>
      make;
};

/// The registered parts, the built-in ones first (encoders, imu, imu+encoders).
const std::vector<LoadEstimatorPart>& load_estimator_parts();
/// Register another part (before scenarios are loaded; not thread-safe against loading).
/// Throws std::invalid_argument for an empty or taken name or a part without a factory.
void register_load_estimator(LoadEstimatorPart part);
/// The part of a name, or null.
const LoadEstimatorPart* find_load_estimator(const std::string& name);
/// Bumped by each registration (the io layer's field registry follows it).
std::size_t load_estimator_generation();

/// estimator.* as configured: the part's name and every part's parameters.
struct LoadEstimatorConfig {
  std::string type = "encoders";
  PartParams params;
  LoadEstimatorContext context;  ///< filled by resolve()
};

/// Whether the configured estimator needs the IMU / the load angles (false for an unknown
/// type).
bool needs_imu(const LoadEstimatorConfig& config);
bool needs_load_angles(const LoadEstimatorConfig& config);
/// The configured part (allocates); std::invalid_argument for an unknown type.
std::unique_ptr<LoadEstimator> make_load_estimator(const LoadEstimatorConfig& config);

}  // namespace slung
