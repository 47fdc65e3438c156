#include "slung/sim/simulator.hpp"

#include <algorithm>
#include <cmath>

namespace slung {

Vec3 ForceHistory::at(double time) const {
  if (t.empty()) return Vec3::Zero();
  if (time <= t.front()) return force_N.front();
  if (time >= t.back()) return force_N.back();
  const auto it = std::upper_bound(t.begin(), t.end(), time);
  const std::size_t i = static_cast<std::size_t>(it - t.begin());
  const double a = (time - t[i - 1]) / (t[i] - t[i - 1]);
  return (1.0 - a) * force_N[i - 1] + a * force_N[i];
}

Vec3 mean_wind_force(const Scenario& s) {
  return s.wind_N + drag_force(s.wind_field.velocity_N, Vec3::Zero(), s.wind_field.drag_area,
                               s.wind_field.air_density);
}

void finalize(Scenario& s) {
  s.attitude.hover_force = s.system.total_mass() * s.system.gravity;
  // turbulence: frozen in the mean wind, scale lengths at the starting altitude
  DrydenParams& t = s.wind_field.turbulence;
  const Vec3& v = s.wind_field.velocity_N;
  t.airspeed = std::max(0.5, std::hypot(v.x(), v.y()));
  t.heading = std::atan2(v.y(), v.x());
  if (!(t.altitude > 0.0)) t.altitude = std::max(3.048, -s.initial.position_N.z());
  // the swing-damping tuning left at "auto": the plant's cable, w_n = sqrt(g / L), NOTES.md zeta
  SwingDampingParams& d = s.damping;
  if (!(d.tuning_length > 0.0)) d.tuning_length = s.system.load.length;
  double omega_n = 0.0, zeta = 0.0;
  swing_tuning(d.tuning_length, s.system.load.mass, s.system.load.damping, s.system.gravity,
               omega_n, zeta);
  if (!(d.omega_n > 0.0)) d.omega_n = omega_n;
  if (d.zeta < 0.0)
    d.zeta = s.system.load.damping /
             (2.0 * s.system.load.mass * d.tuning_length * d.tuning_length * d.omega_n);
  if (!(d.feedback_length > 0.0)) d.feedback_length = d.tuning_length;
}

namespace {

Scenario finalized(Scenario s) {
  finalize(s);
  return s;
}

}  // namespace

// ---- the controller side ---------------------------------------------------------------

FlightController::FlightController(const Scenario& s)
    : scenario_(&s),
      dt_(1.0 / s.simulation.control_rate),
      reference_(s.reference),
      route_(s.route),
      controller_(s.system, s.gains),
      damping_(s.damping, 1.0 / s.simulation.control_rate) {}

void FlightController::reset() {
  const InitialState& init = scenario_->initial;
  reference_.reset(init.position_N);
  damping_.reset(reference_.sample(), init.load.phi, init.load.theta);
  route_.reset();
  // alpha_4:5 starts at the measured load rates so that z2 = 0 at t = 0
  controller_.reset(Vec3::Zero(), Vec2(init.load.phi_dot, init.load.theta_dot));
}

void FlightController::step(double t, const Measurement& m, StepRecord& rec) {
  const Scenario& s = *scenario_;
  ControllerInput in;
  in.eta << m.p_N, m.load.phi, m.load.theta;
  in.nu << m.v_N, m.load.phi_dot, m.load.theta_dot;

  // guidance: route target, then the reference sample at t_k through the damping generator
  rec.target_N = route_.update(m.p_N, dt_);
  rec.waypoint_index = route_.active_index();
  rec.nominal = reference_.sample();
  const Vec3 snap = reference_.snap(rec.nominal, rec.target_N);
  damping_.set_feedback_available(m.load_valid);
  in.reference = damping_.update(rec.nominal, snap, m.load.phi, m.load.theta);
  rec.reference = in.reference;
  rec.schedule_gain = damping_.schedule_gain();
  rec.feedback_offset_N = damping_.feedback().r;

  // control and the autopilot set-point
  controller_.update(in, dt_, rec.control);
  if (s.controller_type == ControllerType::kOpenLoop) {
    // replay: the force of the history; the controller above only reports its errors
    rec.control.force_N = s.open_loop.at(t);
    rec.control.status = ControlStatus::kOk;
  }
  rec.attitude = force_to_attitude(rec.control.force_N, s.yaw, s.attitude, s.attitude_mapping);
}

void FlightController::advance(const Vec3& target_N) { reference_.update(target_N, dt_); }

// ---- the vehicle side ------------------------------------------------------------------

VehicleModel::VehicleModel(const Scenario& s, double dt_plant)
    : scenario_(&s), dt_(dt_plant), turbulence_(s.wind_field.turbulence, dt_plant) {
  reset();
}

void VehicleModel::reset() {
  const Scenario& s = *scenario_;
  const InitialState& init = s.initial;
  plant_ = plant_state_from_angles(init.position_N, init.velocity_N, init.load);
  turbulence_.reset();
  // level, at the desired yaw, holding the total weight
  attitude_ = AttitudeState{};
  attitude_.q_NB = quaternion_zyx(0.0, 0.0, s.yaw);
  attitude_.thrust = s.system.total_mass() * s.system.gravity;
  air_N_ = s.wind_field.velocity_N + turbulence_.gust_N();
}

PlantInput VehicleModel::wind_input(const Vec3& force_N) const {
  const Scenario& s = *scenario_;
  const WindFieldParams& w = s.wind_field;
  PlantInput u{force_N, s.wind_N, Vec3::Zero()};
  if (w.drag_area > 0.0) u.wind_N += drag_force(air_N_, plant_.v_N, w.drag_area, w.air_density);
  if (w.load_drag_area > 0.0) {
    const Vec3 v_load = plant_.v_N + s.system.load.length * plant_.n_dot_N;
    u.load_force_N = drag_force(air_N_, v_load, w.load_drag_area, w.air_density);
  }
  return u;
}

Vec3 VehicleModel::applied_force(const Vec3& force_N) const {
  return scenario_->plant_type == PlantType::kAttitudeLoop ? thrust_force(attitude_) : force_N;
}

void VehicleModel::advance(const Vec3& force_N, const AttitudeSetpoint& sp, int substeps) {
  const Scenario& s = *scenario_;
  for (int i = 0; i < substeps; ++i) {
    if (s.plant_type == PlantType::kAttitudeLoop) {
      // the autopilot at the plant rate: command, motors, then thrust and body together
      double thrust = 0.0;
      Vec3 torque_B;
      attitude_command(attitude_, sp, s.attitude_loop, thrust, torque_B);
      motor_update(attitude_, thrust, torque_B, s.attitude_loop, dt_);
      const Vec3 torque_N = attitude_.q_NB * attitude_.torque_B;
      plant_rk4_step(plant_, wind_input(thrust_force(attitude_)), s.system, dt_);
      attitude_rk4_step(attitude_, torque_N, s.attitude_loop, dt_);
    } else {
      plant_rk4_step(plant_, wind_input(force_N), s.system, dt_);
    }
    air_N_ = s.wind_field.velocity_N + turbulence_.update();
  }
}

// ---- the simulator: sensors between the two ----------------------------------------------

namespace {
int substeps_of(const Scenario& s) {
  const auto n = static_cast<int>(std::lround(s.simulation.plant_rate / s.simulation.control_rate));
  return n < 1 ? 1 : n;
}
}  // namespace

Simulator::Simulator(const Scenario& scenario)
    : scenario_(finalized(scenario)),
      substeps_(substeps_of(scenario_)),
      dt_control_(1.0 / scenario_.simulation.control_rate),
      dt_plant_(dt_control_ / substeps_),
      controller_(scenario_),
      vehicle_(scenario_, dt_plant_),
      sensors_(scenario_.sensors, dt_control_) {
  steps_ = static_cast<std::size_t>(
      std::llround(scenario_.simulation.duration * scenario_.simulation.control_rate));
  reset();
}

void Simulator::reset() {
  vehicle_.reset();
  controller_.reset();
  sensors_.reset(vehicle_.plant());
  k_ = 0;
}

const StepRecord& Simulator::step() {
  StepRecord& rec = record_;
  rec.k = k_;
  rec.t = static_cast<double>(k_) * dt_control_;

  // the truth, and what the sensors make of it (the true state when sensors are off)
  const PlantState& plant = vehicle_.plant();
  rec.plant = plant;
  rec.load = load_angles(plant);
  rec.measured = sensors_.measure(plant, rec.t);

  controller_.step(rec.t, rec.measured, rec);

  // wind and what the plant receives at t_k
  rec.air_N = vehicle_.air_N();
  rec.wind_force_N = vehicle_.wind_input(rec.control.force_N).wind_N;
  rec.applied_force_N = vehicle_.applied_force(rec.control.force_N);
  rec.attitude_rpy = scenario_.plant_type == PlantType::kAttitudeLoop
                         ? euler_zyx(vehicle_.attitude().q_NB)
                         : Vec3(rec.attitude.roll, rec.attitude.pitch, rec.attitude.yaw);

  // advance to t_{k+1}: F (or the set-point) held over the control period
  if (k_ < steps_) {
    vehicle_.advance(rec.control.force_N, rec.attitude, substeps_);
    controller_.advance(rec.target_N);
  }
  ++k_;
  return rec;
}

}  // namespace slung
