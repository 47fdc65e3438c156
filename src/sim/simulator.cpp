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

Simulator::Simulator(const Scenario& scenario)
    : scenario_(finalized(scenario)),
      reference_(scenario_.reference),
      route_(scenario_.route),
      controller_(scenario_.system, scenario_.gains),
      damping_(scenario_.damping, 1.0 / scenario_.simulation.control_rate),
      turbulence_(scenario_.wind_field.turbulence,
                  1.0 / (scenario_.simulation.control_rate *
                         std::max(1.0, std::round(scenario_.simulation.plant_rate /
                                                  scenario_.simulation.control_rate)))),
      sensors_(scenario_.sensors, 1.0 / scenario_.simulation.control_rate) {
  const SimulationParams& sim = scenario_.simulation;
  dt_control_ = 1.0 / sim.control_rate;
  substeps_ = static_cast<int>(std::lround(sim.plant_rate / sim.control_rate));
  if (substeps_ < 1) substeps_ = 1;
  dt_plant_ = dt_control_ / substeps_;
  steps_ = static_cast<std::size_t>(std::llround(sim.duration * sim.control_rate));
  reset();
}

void Simulator::reset() {
  const InitialState& init = scenario_.initial;
  plant_ = plant_state_from_angles(init.position_N, init.velocity_N, init.load);
  reference_.reset(init.position_N);
  damping_.reset(reference_.sample(), init.load.phi, init.load.theta);
  route_.reset();
  turbulence_.reset();
  sensors_.reset(plant_);
  // level, at the desired yaw, holding the total weight
  attitude_ = AttitudeState{};
  attitude_.q_NB = quaternion_zyx(0.0, 0.0, scenario_.yaw);
  attitude_.thrust = scenario_.system.total_mass() * scenario_.system.gravity;
  air_N_ = scenario_.wind_field.velocity_N + turbulence_.gust_N();
  // alpha_4:5 starts at the measured load rates so that z2 = 0 at t = 0
  controller_.reset(Vec3::Zero(), Vec2(init.load.phi_dot, init.load.theta_dot));
  k_ = 0;
}

PlantInput Simulator::wind_input(const Vec3& force_N) const {
  const WindFieldParams& w = scenario_.wind_field;
  PlantInput u{force_N, scenario_.wind_N, Vec3::Zero()};
  if (w.drag_area > 0.0) u.wind_N += drag_force(air_N_, plant_.v_N, w.drag_area, w.air_density);
  if (w.load_drag_area > 0.0) {
    const Vec3 v_load = plant_.v_N + scenario_.system.load.length * plant_.n_dot_N;
    u.load_force_N = drag_force(air_N_, v_load, w.load_drag_area, w.air_density);
  }
  return u;
}

void Simulator::advance_plant(const ControllerOutput& control, const AttitudeSetpoint& sp) {
  for (int i = 0; i < substeps_; ++i) {
    if (scenario_.plant_type == PlantType::kAttitudeLoop) {
      // the autopilot at the plant rate: command, motors, then thrust and body together
      double thrust = 0.0;
      Vec3 torque_B;
      attitude_command(attitude_, sp, scenario_.attitude_loop, thrust, torque_B);
      motor_update(attitude_, thrust, torque_B, scenario_.attitude_loop, dt_plant_);
      const Vec3 torque_N = attitude_.q_NB * attitude_.torque_B;
      plant_rk4_step(plant_, wind_input(thrust_force(attitude_)), scenario_.system, dt_plant_);
      attitude_rk4_step(attitude_, torque_N, scenario_.attitude_loop, dt_plant_);
    } else {
      plant_rk4_step(plant_, wind_input(control.force_N), scenario_.system, dt_plant_);
    }
    air_N_ = scenario_.wind_field.velocity_N + turbulence_.update();
  }
}

const StepRecord& Simulator::step() {
  StepRecord& rec = record_;
  rec.k = k_;
  rec.t = static_cast<double>(k_) * dt_control_;

  // the truth, and what the sensors make of it (the true state when sensors are off)
  rec.plant = plant_;
  rec.load = load_angles(plant_);
  ControllerInput in;
  rec.measured = sensors_.measure(plant_, rec.t);
  const Measurement& m = rec.measured;
  in.eta << m.p_N, m.load.phi, m.load.theta;
  in.nu << m.v_N, m.load.phi_dot, m.load.theta_dot;

  // guidance: route target, then the reference sample at t_k
  rec.target_N = route_.update(m.p_N, dt_control_);
  rec.waypoint_index = route_.active_index();
  rec.nominal = reference_.sample();
  const Vec3 snap = reference_.snap(rec.nominal, rec.target_N);
  damping_.set_feedback_available(m.load_valid);
  in.reference = damping_.update(rec.nominal, snap, m.load.phi, m.load.theta);
  rec.reference = in.reference;
  rec.schedule_gain = damping_.schedule_gain();
  rec.feedback_offset_N = damping_.feedback().r;

  // control and the autopilot set-point
  controller_.update(in, dt_control_, rec.control);
  if (scenario_.controller_type == ControllerType::kOpenLoop) {
    // replay: the force of the history; the controller above only reports its errors
    rec.control.force_N = scenario_.open_loop.at(rec.t);
    rec.control.status = ControlStatus::kOk;
  }
  rec.attitude = force_to_attitude(rec.control.force_N, scenario_.yaw, scenario_.attitude,
                                   scenario_.attitude_mapping);

  // wind at t_k
  rec.air_N = air_N_;
  rec.wind_force_N = wind_input(rec.control.force_N).wind_N;

  rec.applied_force_N = scenario_.plant_type == PlantType::kAttitudeLoop ? thrust_force(attitude_)
                                                                         : rec.control.force_N;
  rec.attitude_rpy = scenario_.plant_type == PlantType::kAttitudeLoop
                         ? euler_zyx(attitude_.q_NB)
                         : Vec3(rec.attitude.roll, rec.attitude.pitch, rec.attitude.yaw);

  // advance to t_{k+1}: F (or the set-point) held over the control period
  if (k_ < steps_) {
    advance_plant(rec.control, rec.attitude);
    reference_.update(rec.target_N, dt_control_);
  }
  ++k_;
  return rec;
}

}  // namespace slung
