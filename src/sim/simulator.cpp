#include "slung/sim/simulator.hpp"

#include <cmath>

namespace slung {

void finalize(Scenario& s) {
  s.attitude.hover_force = s.system.total_mass() * s.system.gravity;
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
      damping_(scenario_.damping, 1.0 / scenario_.simulation.control_rate) {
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
  // alpha_4:5 starts at the measured load rates so that z2 = 0 at t = 0
  controller_.reset(Vec3::Zero(), Vec2(init.load.phi_dot, init.load.theta_dot));
  k_ = 0;
}

const StepRecord& Simulator::step() {
  StepRecord& rec = record_;
  rec.k = k_;
  rec.t = static_cast<double>(k_) * dt_control_;

  // measure (the paper's full-state feedback)
  rec.plant = plant_;
  rec.load = load_angles(plant_);
  ControllerInput in;
  in.eta << plant_.p_N, rec.load.phi, rec.load.theta;
  in.nu << plant_.v_N, rec.load.phi_dot, rec.load.theta_dot;

  // guidance: route target, then the reference sample at t_k
  rec.target_N = route_.update(plant_.p_N, dt_control_);
  rec.waypoint_index = route_.active_index();
  rec.nominal = reference_.sample();
  const Vec3 snap = reference_.snap(rec.nominal, rec.target_N);
  in.reference = damping_.update(rec.nominal, snap, rec.load.phi, rec.load.theta);
  rec.reference = in.reference;
  rec.schedule_gain = damping_.schedule_gain();
  rec.feedback_offset_N = damping_.feedback().r;

  // control and the autopilot set-point
  controller_.update(in, dt_control_, rec.control);
  rec.attitude = force_to_attitude(rec.control.force_N, scenario_.yaw, scenario_.attitude,
                                   scenario_.attitude_mapping);

  // advance to t_{k+1}: F held over the control period
  if (k_ < steps_) {
    const PlantInput u{rec.control.force_N, scenario_.wind_N};
    for (int i = 0; i < substeps_; ++i) plant_rk4_step(plant_, u, scenario_.system, dt_plant_);
    reference_.update(rec.target_N, dt_control_);
  }
  ++k_;
  return rec;
}

}  // namespace slung
