#pragma once
// The closed loop of Fig. 16: waypoint route -> reference model -> swing-damping generator
// (Fig. 14) -> backstepping controller -> force F held over the control period (zero-order hold) ->
// unit-vector plant integrated by RK4 at the plant rate. Deterministic; step() never
// allocates.

#include <cstddef>

#include "slung/control/backstepping.hpp"
#include "slung/control/force_to_attitude.hpp"
#include "slung/guidance/reference_model.hpp"
#include "slung/guidance/route.hpp"
#include "slung/model/attitude.hpp"
#include "slung/model/plant.hpp"
#include "slung/model/wind.hpp"
#include "slung/shaping/swing_damping.hpp"
#include "slung/sim/scenario.hpp"
#include "slung/sim/sensors.hpp"

namespace slung {

/// One row of the log: the loop at control step k, time t_k = k / control_rate.
struct StepRecord {
  std::size_t k = 0;
  double t = 0.0;                ///< [s]
  PlantState plant;              ///< true state at t_k
  LoadAngles load;               ///< phi_L, theta_L and rates at t_k
  Vec3 target_N = Vec3::Zero();  ///< active waypoint [m]
  std::size_t waypoint_index = 0;
  ReferenceSample nominal;                ///< the reference model's output, before swing damping
  ReferenceSample reference;              ///< r, dr, ddr, dddr given to the controller
  double schedule_gain = 1.0;             ///< S(p_k) of the swing-damping generator
  Vec3 feedback_offset_N = Vec3::Zero();  ///< xi_D position part [m] (before S)
  ControllerOutput control;               ///< F, w_hat, alpha_4:5, errors, status
  AttitudeSetpoint attitude;              ///< Appendix A set-point for F
  Measurement measured;                   ///< what the controller measured at t_k
  Vec3 air_N = Vec3::Zero();              ///< wind velocity (mean + gust) at t_k [m/s]
  Vec3 applied_force_N = Vec3::Zero();  ///< force the plant receives at t_k [N] (F, or the thrust)
  Vec3 attitude_rpy = Vec3::Zero();     ///< actual roll, pitch, yaw at t_k [rad] (attitude loop)
  Vec3 wind_force_N = Vec3::Zero();     ///< total wind force on the UAV at t_k [N]
};

/// The controller side of the loop (what runs on the companion computer): waypoint route,
/// reference model, swing-damping generator, backstepping controller (or open-loop replay)
/// and the Appendix A mapping. Fed with measurements; no plant. Used by Simulator and by a
/// flight bridge alike, so both fly the same controller.
class FlightController {
 public:
  /// The scenario must be finalized (finalize()).
  explicit FlightController(const Scenario& scenario);

  /// Start at rest at the initial position, with the initial swing.
  void reset();
  /// The control step at time t [s] from a measurement: fills target_N, waypoint_index,
  /// nominal, reference, schedule_gain, feedback_offset_N, control and attitude of `record`.
  void step(double t, const Measurement& measurement, StepRecord& record);
  /// Advance the reference model to the next control step.
  void advance(const Vec3& target_N);

  const WaypointRoute& route() const { return route_; }
  const SwingDampingGenerator& damping() const { return damping_; }
  void set_damping_mode(const DampingMode& mode) { damping_.set_mode(mode); }

 private:
  const Scenario* scenario_;
  double dt_;
  ReferenceModel reference_;
  WaypointRoute route_;
  BacksteppingController controller_;
  SwingDampingGenerator damping_;
};

/// The vehicle side: the plant (ideal force or attitude loop) in the wind.
class VehicleModel {
 public:
  /// The scenario must be finalized. dt_plant: the RK4 step [s].
  VehicleModel(const Scenario& scenario, double dt_plant);

  void reset();
  /// Advance by `substeps` plant steps with F (ideal force) or the set-point (attitude loop)
  /// held, the wind updated every step.
  void advance(const Vec3& force_N, const AttitudeSetpoint& setpoint, int substeps);

  const PlantState& plant() const { return plant_; }
  const AttitudeState& attitude() const { return attitude_; }
  const Vec3& air_N() const { return air_N_; }
  /// F plus the wind forces on UAV and load at the current state.
  PlantInput wind_input(const Vec3& force_N) const;
  /// The force the plant receives now for a commanded F [N].
  Vec3 applied_force(const Vec3& force_N) const;

 private:
  const Scenario* scenario_;
  double dt_;
  DrydenTurbulence turbulence_;
  PlantState plant_;
  AttitudeState attitude_;
  Vec3 air_N_ = Vec3::Zero();
};

class Simulator {
 public:
  explicit Simulator(const Scenario& scenario);
  Simulator(const Simulator&) = delete;  // its parts point at its own scenario
  Simulator& operator=(const Simulator&) = delete;

  void reset();
  /// True once the record at t = duration has been produced.
  bool done() const { return k_ > steps_; }
  /// Compute and return the record for t_k, then advance the plant to t_{k+1}.
  const StepRecord& step();

  const Scenario& scenario() const { return scenario_; }
  const WaypointRoute& route() const { return controller_.route(); }
  const SwingDampingGenerator& damping() const { return controller_.damping(); }
  /// Change the swing-damping mode in flight (blended over damping.switch_time).
  void set_damping_mode(const DampingMode& mode) { controller_.set_damping_mode(mode); }
  std::size_t control_steps() const { return steps_; }
  double control_period() const { return dt_control_; }

 private:
  Scenario scenario_;
  int substeps_ = 1;
  double dt_control_ = 0.02;
  double dt_plant_ = 0.001;
  FlightController controller_;
  VehicleModel vehicle_;
  SensorSuite sensors_;
  StepRecord record_;
  std::size_t k_ = 0;
  std::size_t steps_ = 0;
};

}  // namespace slung
