#pragma once
// A scenario resolved once into an immutable configuration (as MuJoCo compiles a model):
// every "auto" value derived, every part's parameters in its own slice. The flight
// controller, the vehicle model, the sensors and the analysis are each built from their
// slice and never write back. resolve() is pure.

#include <cstddef>
#include <vector>

#include "slung/control/flight_controller.hpp"
#include "slung/model/rotors.hpp"
#include "slung/sim/scenario.hpp"

namespace slung {

/// The vehicle side: the plant in the wind.
struct VehicleConfig {
  SlungParams system;          ///< the true vehicle and load
  Vec3 wind_N = Vec3::Zero();  ///< constant wind force on the UAV [N]
  WindFieldParams wind;        ///< mean wind, drag and Dryden gusts (scale lengths resolved)
  std::string plant = kIdealForcePlant;  ///< plant.type (model/plant_model.hpp)
  PartParams plant_params;               ///< the plants' parameters by part
  RotorParams rotors;  ///< the motors, when the autopilot's PWM drives them (slung physics)
  InitialState initial;
  double yaw = 0.0;             ///< initial heading [rad]
  double plant_period = 0.001;  ///< RK4 step [s]
  int substeps = 20;            ///< plant steps per control period
};

/// The bounds beyond which a run has diverged (resolved from analysis.*).
struct DivergenceLimits {
  double tracking_error_m = 100.0;  ///< |p - r| [m]
  double swing_deg = 90.0;          ///< [deg]
  double wind_estimate = 270.0;     ///< |w_hat| [N]
};

/// What the metrics need beyond the records.
struct AnalysisConfig {
  AnalysisParams params;
  DivergenceLimits divergence;
  Vec3 goal_N = Vec3::Zero();  ///< the last waypoint [m]
  std::size_t waypoint_count = 1;
  Vec3 mean_wind_force_N = Vec3::Zero();  ///< w of the wind-estimate error [N]
  double duration = 60.0;                 ///< [s]
  double cable_length = 4.2;              ///< the true L [m] (the load's position)
  double hover_force = 2.75 * 9.81;       ///< (m_c + m_L) g [N] (the thrust use)
  double gravity = 9.81;                  ///< g [m/s^2] (the swing band of the spectrum)
  double control_period = 0.02;           ///< [s] (the records' spacing)
};

struct Config {
  SimulationParams simulation;
  double control_period = 0.02;  ///< [s]
  std::size_t steps = 3000;      ///< control periods in the run (records: steps + 1)
  FlightControllerConfig controller;
  VehicleConfig vehicle;
  SensorParams sensors;
  AnalysisConfig analysis;
};

/// The mean wind force on the UAV at rest [N]: wind_N plus the drag of the mean wind.
Vec3 mean_wind_force(const Scenario& scenario);

/// The configuration a scenario means: the hover thrust scaling from the masses, the damping
/// tuning left at auto (tuning length = controller.model.load_length, itself auto =
/// load.length; w_n = sqrt(g / L), zeta of the pendulum,
/// tau_d of eq. (64), feedback length = tuning length), the Dryden altitude, airspeed and
/// heading. The scenario must be valid (the io layer checks every field).
Config resolve(const Scenario& scenario);

}  // namespace slung
