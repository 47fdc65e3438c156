#include "slung/sim/simulator.hpp"

#include <cmath>

namespace slung {

// ---- the vehicle side ------------------------------------------------------------------

VehicleModel::VehicleModel(const VehicleConfig& config)
    : config_(config), turbulence_(config_.wind.turbulence, config_.plant_period) {
  reset();
}

void VehicleModel::reset() {
  const VehicleConfig& c = config_;
  plant_ = plant_state_from_angles(c.initial.position_N, c.initial.velocity_N, c.initial.load);
  turbulence_.reset();
  // level, at the desired yaw, holding the total weight
  attitude_ = AttitudeState{};
  attitude_.q_NB = quaternion_zyx(0.0, 0.0, c.yaw);
  attitude_.thrust = c.system.total_mass() * c.system.gravity;
  air_N_ = c.wind.velocity_N + turbulence_.gust_N();
  v_before_ = plant_.v_N;
  advanced_ = 0.0;
  q_setpoint_ = q_setpoint_before_ = attitude_.q_NB;
  rotor_thrusts_.fill(0.0);  // the motors stopped, the vehicle on its launch support
  supported_ = true;
}

// thrust and body together under the motors' thrust and torque now, in the wind
void VehicleModel::step_rigid_body(double dt) {
  const Vec3 torque_N = attitude_.q_NB * attitude_.torque_B;
  plant_rk4_step(plant_, wind_input(thrust_force(attitude_)), config_.system, dt);
  attitude_rk4_step(attitude_, torque_N, config_.attitude_loop, dt);
}

void VehicleModel::advance_rotors(const RotorArray& pwm_us, int substeps) {
  const VehicleConfig& c = config_;
  const double dt = c.plant_period;
  v_before_ = plant_.v_N;
  advanced_ = dt * substeps;
  const double weight = c.system.total_mass() * c.system.gravity;
  for (int i = 0; i < substeps; ++i) {
    rotor_update(rotor_thrusts_, pwm_us, c.rotors, dt);
    rotor_wrench(rotor_thrusts_, c.rotors, attitude_.thrust, attitude_.torque_B);
    if (supported_ && attitude_.thrust > weight) supported_ = false;  // lifted off
    if (!supported_) step_rigid_body(dt);
    air_N_ = c.wind.velocity_N + turbulence_.update();
  }
}

ImuTruth VehicleModel::imu_truth() const {
  const Vec3 g_N(0.0, 0.0, config_.system.gravity);
  const Vec3 f_N = advanced_ > 0.0 ? Vec3((plant_.v_N - v_before_) / advanced_ - g_N) : Vec3(-g_N);
  ImuTruth t;
  if (config_.plant == PlantType::kAttitudeLoop) {
    t.q_NB = attitude_.q_NB;
    t.rate_B = attitude_.omega_B;
  } else {
    t.q_NB = q_setpoint_;
    if (advanced_ > 0.0) {  // the rotation from the set-point before to now, over the period
      const Eigen::AngleAxisd turn(q_setpoint_before_.conjugate() * q_setpoint_);
      t.rate_B = turn.axis() * (turn.angle() / advanced_);
    }
  }
  t.specific_force_B = t.q_NB.conjugate() * f_N;
  return t;
}

void VehicleModel::set_state(const PlantState& plant, const AttitudeState& attitude) {
  plant_ = plant;
  attitude_ = attitude;
}

PlantInput VehicleModel::wind_input(const Vec3& force_N) const {
  const WindFieldParams& w = config_.wind;
  PlantInput u{force_N, config_.wind_N, Vec3::Zero()};
  if (w.drag_area > 0.0) u.wind_N += drag_force(air_N_, plant_.v_N, w.drag_area, w.air_density);
  if (w.load_drag_area > 0.0) {
    u.load_force_N = drag_force(air_N_, load_velocity(plant_, config_.system.load.length),
                                w.load_drag_area, w.air_density);
  }
  return u;
}

Vec3 VehicleModel::applied_force(const Vec3& force_N) const {
  return config_.plant == PlantType::kAttitudeLoop ? thrust_force(attitude_) : force_N;
}

void VehicleModel::advance(const Vec3& force_N, const AttitudeSetpoint& sp, int substeps) {
  const VehicleConfig& c = config_;
  const double dt = c.plant_period;
  v_before_ = plant_.v_N;
  advanced_ = dt * substeps;
  if (c.plant == PlantType::kIdealForce) {  // its attitude is the set-point's (for the IMU)
    q_setpoint_before_ = q_setpoint_;
    q_setpoint_ = quaternion_zyx(sp.roll, sp.pitch, sp.yaw);
  }
  for (int i = 0; i < substeps; ++i) {
    if (c.plant == PlantType::kAttitudeLoop) {
      // the autopilot at the plant rate: command, motors, then thrust and body together
      double thrust = 0.0;
      Vec3 torque_B;
      attitude_command(attitude_, sp, c.attitude_loop, thrust, torque_B);
      motor_update(attitude_, thrust, torque_B, c.attitude_loop, dt);
      step_rigid_body(dt);
    } else {
      plant_rk4_step(plant_, wind_input(force_N), c.system, dt);
    }
    air_N_ = c.wind.velocity_N + turbulence_.update();
  }
}

// ---- the simulated plant side: the vehicle through its sensors ---------------------------

SimulatedVehicle::SimulatedVehicle(const VehicleConfig& vehicle, const SensorParams& sensors,
                                   double control_period)
    : vehicle_(vehicle), sensors_(sensors, control_period, vehicle.system.load.length) {
  reset();
}

void SimulatedVehicle::reset() {
  vehicle_.reset();
  sensors_.reset(vehicle_.plant());
}

bool SimulatedVehicle::sense(StepRecord& rec) {
  // the truth, and what the sensors make of it (the true state when sensors are off)
  const PlantState& plant = vehicle_.plant();
  rec.plant = plant;
  rec.load = load_angles(plant);
  sensors_.measure(plant, rec.t);
  rec.measured = sensors_.measure_imu(vehicle_.imu_truth(), rec.t);
  return true;
}

void SimulatedVehicle::actuate(StepRecord& rec, bool last) {
  // wind and what the plant receives at t_k
  rec.air_N = vehicle_.air_N();
  rec.wind_force_N = vehicle_.wind_input(rec.control.force_N).wind_N;
  rec.applied_force_N = vehicle_.applied_force(rec.control.force_N);
  rec.attitude_rpy = vehicle_.config().plant == PlantType::kAttitudeLoop
                         ? euler_zyx(vehicle_.attitude().q_NB)
                         : Vec3(rec.attitude.roll, rec.attitude.pitch, rec.attitude.yaw);
  // advance to t_{k+1}: F (or the set-point) held over the control period
  if (!last) vehicle_.advance(rec.control.force_N, rec.attitude, vehicle_.config().substeps);
}

// ---- the loop ----------------------------------------------------------------------------

const StepRecord& ClosedLoop::step() {
  StepRecord& rec = record_;
  rec.k = k_;
  rec.t = static_cast<double>(k_) * dt_;
  if (!io_->sense(rec)) {
    stopped_ = true;
    return rec;
  }
  static_cast<FlightCommand&>(rec) = controller_->update(rec.t, rec.measured);
  io_->actuate(rec, k_ >= steps_);
  ++k_;
  return rec;
}

Simulator::Simulator(const Config& config) : Simulator(config, nullptr) {}

Simulator::Simulator(const Config& config, std::unique_ptr<Controller> controller)
    : config_(config),
      controller_(config_.controller, std::move(controller)),
      vehicle_(config_.vehicle, config_.sensors, config_.control_period),
      loop_(controller_, vehicle_, config_.control_period, config_.steps) {}

void Simulator::reset() {
  vehicle_.reset();
  controller_.reset();
  loop_.reset();
}

}  // namespace slung
