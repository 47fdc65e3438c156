#include "slung/control/geometric.hpp"

#include <Eigen/Geometry>
#include <cmath>

#include "baseline_common.hpp"
#include "slung/control/flight_controller.hpp"
#include "slung/model/plant.hpp"

namespace slung {

GeometricLaw::GeometricLaw(const SlungParams& model, const GeometricGains& g)
    : model_(model), gains_(g) {
  const double M = model.total_mass();
  const double mcl = model.vehicle.mass * model.load.length;
  kx_ = M * g.load_frequency * g.load_frequency;
  kv_ = 2.0 * g.load_damping * M * g.load_frequency;
  kq_ = mcl * g.cable_frequency * g.cable_frequency;
  kw_ = 2.0 * g.cable_damping * mcl * g.cable_frequency;
  ki_ = kx_ * g.integral_rate;
  last_force_ = detail::hover_force(model);
}

void GeometricLaw::start(const ControllerInput&) {
  integral_.setZero();
  last_dn_d_.setZero();
  have_last_ = false;
  n_c_ = Vec3::UnitZ();
  last_force_ = detail::hover_force(model_);
}

ControlStatus GeometricLaw::step(const ControllerInput& in, double dt, ControllerOutput& out) {
  if (!detail::valid_time_step(dt))
    return detail::hold(out, last_force_, ControlStatus::kInvalidTimeStep);
  if (!detail::valid_input(in)) return detail::hold(out, last_force_, ControlStatus::kInvalidInput);
  const double M = model_.total_mass();
  const double L = model_.load.length;
  const double mcl = model_.vehicle.mass * L;
  const double g = model_.gravity;
  const Vec3 e3 = Vec3::UnitZ();

  // the measured cable direction and rate from the load angles
  PlantState s = plant_state_from_angles(in.eta.head<3>(), in.nu.head<3>(),
                                         LoadAngles{in.eta(3), in.eta(4), in.nu(3), in.nu(4)});
  const Vec3& n = s.n_N;
  const Vec3& dn = s.n_dot_N;
  const Vec3 x_L = s.p_N + L * n;
  const Vec3 v_L = s.v_N + L * dn;
  // the load's reference hangs under the UAV's
  const ReferenceSample& r = in.reference;
  const Vec3 e_x = x_L - (r.r + L * e3);
  const Vec3 e_v = v_L - r.dr;

  const Vec3 i_next = saturate_norm(integral_ + ki_ * dt * e_x, gains_.integral_limit);
  const Vec3 A = -kx_ * e_x - kv_ * e_v - i_next + M * (r.ddr - g * e3);
  const double a_norm = A.norm();
  if (!(a_norm > 1e-6 * M * g))
    return detail::hold(out, last_force_, ControlStatus::kNumericalFailure);
  const Vec3 n_d = -A / a_norm;
  // flat feed-forward of the cable direction: the reference's own A and its rate
  const Vec3 A_ref = M * (r.ddr - g * e3);
  const double ar = A_ref.norm();
  Vec3 dn_d = Vec3::Zero();
  if (ar > 1e-6 * M * g) {
    const Vec3 u = A_ref / ar;
    const Vec3 dA = M * r.dddr;
    dn_d = -(dA - u.dot(dA) * u) / ar;
  }
  const Vec3 ddn_d = have_last_ ? Vec3((dn_d - last_dn_d_) / dt) : Vec3::Zero();

  const Vec3 F_n = (A.dot(n) + mcl * dn.squaredNorm()) * n;
  const Vec3 e_q = n.cross(n.cross(n_d));
  const Vec3 e_w = dn - n_d.cross(dn_d).cross(n);
  const Vec3 F_pd = -kq_ * e_q - kw_ * e_w;
  const Vec3 F_ff = mcl * n.dot(n_d.cross(dn_d)) * n.cross(dn) + mcl * n_d.cross(ddn_d).cross(n);
  const Vec3 f = F_n - F_pd - F_ff;
  if (!f.allFinite()) return detail::hold(out, last_force_, ControlStatus::kNumericalFailure);

  integral_ = i_next;
  last_dn_d_ = dn_d;
  have_last_ = true;
  n_c_ = n_d;
  // I converges to the wind force w on the UAV
  return detail::accept(in, f, integral_, last_force_, out);
}

namespace {
void geometric_fields(ParamFieldSink& f) {
  number_field<GeometricGains>(f, "geometric", "geometric.load_frequency", "rad/s",
                               positive_range(), "w_x of the load-position loop: k_x = M w_x^2",
                               &GeometricGains::load_frequency);
  number_field<GeometricGains>(f, "geometric", "geometric.load_damping", "-", positive_range(),
                               "zeta_x of the load-position loop: k_v = 2 zeta_x M w_x",
                               &GeometricGains::load_damping);
  number_field<GeometricGains>(
      f, "geometric", "geometric.cable_frequency", "rad/s", positive_range(),
      "w_q of the cable-direction loop: k_q = m_c L w_q^2", &GeometricGains::cable_frequency);
  number_field<GeometricGains>(f, "geometric", "geometric.cable_damping", "-", positive_range(),
                               "zeta_q of the cable-direction loop: k_w = 2 zeta_q m_c L w_q",
                               &GeometricGains::cable_damping);
  number_field<GeometricGains>(
      f, "geometric", "geometric.integral_rate", "1/s", non_negative_range(),
      "w_i of the load-position integral, k_i = k_x w_i (0 = the paper's law)",
      &GeometricGains::integral_rate);
  number_field<GeometricGains>(f, "geometric", "geometric.integral_limit", "N",
                               non_negative_range(), "Cap on the integral force |I|",
                               &GeometricGains::integral_limit);
}
}  // namespace

ControllerPart geometric_part() {
  return feedback_part("geometric", "Sreenath-Lee-Kumar load-position control", &geometric_fields,
                       [](const FlightControllerConfig& c) -> std::unique_ptr<Controller> {
                         return std::make_unique<GeometricLaw>(
                             c.model, c.params.value<GeometricGains>("geometric"));
                       });
}

}  // namespace slung
