#pragma once
// Everything one closed-loop simulation needs, as plain data. The io layer fills it from
// YAML (validating every field); the defaults are the paper's Table 1 vehicle and the
// starting gains of NOTES.md.

#include <cstdint>
#include <string>
#include <vector>

#include "slung/control/backstepping.hpp"
#include "slung/control/force_to_attitude.hpp"
#include "slung/guidance/reference_model.hpp"
#include "slung/guidance/route.hpp"
#include "slung/model/attitude.hpp"
#include "slung/model/params.hpp"
#include "slung/model/plant.hpp"
#include "slung/model/wind.hpp"
#include "slung/shaping/swing_damping.hpp"
#include "slung/sim/sensors.hpp"

namespace slung {

struct InitialState {
  Vec3 position_N = Vec3(0.0, 0.0, -10.0);  ///< UAV position [m] (10 m up)
  Vec3 velocity_N = Vec3::Zero();           ///< UAV velocity [m/s]
  LoadAngles load;  ///< initial swing: phi_L, theta_L [rad] and rates [rad/s]
};

struct SimulationParams {
  double duration = 60.0;      ///< [s]
  double control_rate = 50.0;  ///< controller and reference-model rate [Hz]
  double plant_rate = 1000.0;  ///< RK4 plant rate [Hz]; an integer multiple of control_rate
};

/// How the damping metrics choose their window (docs/outputs.md).
enum class ResidualWindow : unsigned char {
  kAfterArrival,  ///< from 10 s after the nominal reference reaches the goal, for 20 s
  kRoute,         ///< from departure (nominal reference moving) to the end of the run
};

struct AnalysisParams {
  ResidualWindow residual_window = ResidualWindow::kAfterArrival;
  double arrival_tolerance = 0.1;  ///< [m] a reference has arrived within this of the goal
  double settle_threshold = 1.0;   ///< [deg] swing amplitude of the settling time
};

/// What turns the controller's force into motion.
enum class PlantType : unsigned char {
  kIdealForce,    ///< F acts on the UAV directly (the paper's simulation)
  kAttitudeLoop,  ///< F -> Appendix A set-point -> autopilot attitude loop -> thrust along body -z
};

/// An open-loop force history F(t) [N] (NED), linearly interpolated, held outside its span.
struct ForceHistory {
  std::vector<double> t;  ///< [s], increasing
  std::vector<Vec3> force_N;
  std::string source;  ///< where it was read from (for the effective scenario)
  Vec3 at(double time) const;
};

enum class ControllerType : unsigned char {
  kBackstepping,  ///< Theorem 1
  kOpenLoop,      ///< replay a ForceHistory (no feedback)
};

/// Autopilot conventions of the flight bridge (`slung fly` / `slung sitl`).
struct FlightParams {
  enum class Autopilot : unsigned char { kArduPilot, kPx4 } autopilot = Autopilot::kArduPilot;
  std::uint32_t mode_number =
      4;  ///< ArduPilot: the custom_mode that allows commanding (GUIDED = 4, GUIDED_NOGPS = 20)
  double link_timeout = 0.5;      ///< [s] stop commanding when state or encoder data are older
  double swing_limit_deg = 45.0;  ///< stop commanding beyond this swing
  double start_timeout = 10.0;    ///< [s] wait this long for the vehicle in the commanded mode
};

struct Scenario {
  std::string name = "scenario";
  std::string description;
  SlungParams system;          ///< the plant, and the controller's model of it
  Vec3 wind_N = Vec3::Zero();  ///< w: constant wind force on the UAV [N], unknown to F
  WindFieldParams wind_field;  ///< wind velocity, gusts and drag (on top of wind_N)
  BacksteppingGains gains;
  ControllerType controller_type = ControllerType::kBackstepping;
  ForceHistory open_loop;  ///< the force of kOpenLoop
  ReferenceModelParams reference;
  AttitudeLimits attitude;  ///< hover_force is set from `system` by finalize()
  AttitudeMapping attitude_mapping = AttitudeMapping::kExact;
  double yaw = 0.0;                             ///< psi_d [rad], held constant
  RouteParams route{{Vec3(20.0, 0.0, -10.0)}};  ///< waypoints; default: the 20 m step of Sec. 5.2
  PlantType plant_type = PlantType::kIdealForce;
  AttitudeLoopParams attitude_loop;  ///< the rigid body and autopilot of kAttitudeLoop
  SwingDampingParams damping;        ///< Fig. 14 generator; mode none by default
  SensorParams sensors;              ///< what the controller measures (off: the true state)
  InitialState initial;
  SimulationParams simulation;
  AnalysisParams analysis;
  FlightParams flight;
};

/// The mean wind force on the UAV at rest [N]: wind_N plus the drag of the mean wind.
Vec3 mean_wind_force(const Scenario& scenario);

/// Derived fields: the thrust scaling that makes hover_thrust hold (m_c + m_L) g, and the
/// damping generator's tuning (length, w_n, zeta, feedback length) where left at "auto".
void finalize(Scenario& scenario);

}  // namespace slung
