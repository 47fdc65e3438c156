#pragma once
// Geometric load-position control of a quadrotor with a cable-suspended load (Sreenath,
// Lee, Kumar, "Geometric control and differential flatness of a quadrotor UAV with a
// cable-suspended load", IEEE CDC 2013, Sec. IV), written in NED with n the unit vector from
// the UAV to the load (the paper's q), M = m_c + m_L, l = L:
//
//   e_x = x_L - x_Ld,  e_v = v_L - v_Ld,  x_L = p + L n,  v_L = v + L dn
//   A   = -k_x e_x - k_v e_v - I + M (a_Ld - g e3)            (the load's required force)
//   n_c = -A / |A|                                               (cable direction command)
//   F_n = (A . n + m_c L |dn|^2) n                               (along the cable)
//   e_q = n x (n x n_d),  e_w = dn - (n_d x dn_d) x n
//   F_pd = -k_q e_q - k_w e_w
//   F_ff = m_c L (n . (n_d x dn_d)) (n x dn) + m_c L (n_d x ddn_d) x n
//   F    = F_n - F_pd - F_ff
//
// which is the paper's law with gravity along +e3 (NED): then M (a_L - g e3) = (n.F - m_c L
// |dn|^2) n and m_c L (ddn + |dn|^2 n) = n x (n x F). F is the thrust vector f R e3 that the
// paper's attitude controller on SO(3) realizes; here the autopilot's attitude loop realizes
// it through the Appendix A mapping, like every controller in slung. n_d = n_c; its rates are
// the differentially flat ones of the reference (dn_d from the jerk, ddn_d by differencing
// dn_d over a control period). The integral I' = k_i e_x (|I| <= integral_limit) is an
// addition for the unknown wind force (the paper has none); k_i = 0 is the paper's law.
// Gains are given as frequencies so that they scale with the vehicle:
//   k_x = M w_x^2, k_v = 2 zeta_x M w_x, k_q = m_c L w_q^2, k_w = 2 zeta_q m_c L w_q, k_i = k_x
//   w_i.

#include "slung/control/controller.hpp"

namespace slung {

struct GeometricGains {
  double load_frequency = 1.0;   ///< w_x of the load-position loop [rad/s]
  double load_damping = 1.0;     ///< zeta_x [-]
  double cable_frequency = 3.0;  ///< w_q of the cable-direction loop [rad/s]
  double cable_damping = 0.8;    ///< zeta_q [-]
  double integral_rate = 0.2;    ///< w_i [1/s] (0 = the paper's law, no integral)
  double integral_limit = 50.0;  ///< |I| cap [N]
};

class GeometricLaw final : public CopyableController<GeometricLaw> {
 public:
  GeometricLaw(const SlungParams& model, const GeometricGains& gains);
  void start(const ControllerInput& initial) override;
  ControlStatus step(const ControllerInput& input, double dt, ControllerOutput& output) override;
  const char* name() const override { return "geometric"; }
  void visit_state(StateVisitor& v) override {
    v("integral", integral_);
    v("last_dn_d", last_dn_d_);
  }
  /// The cable-direction command n_c of the last step.
  const Vec3& cable_command() const { return n_c_; }

 private:
  SlungParams model_;
  GeometricGains gains_;
  double kx_, kv_, kq_, kw_, ki_;
  Vec3 integral_ = Vec3::Zero();  ///< I [N]
  Vec3 last_dn_d_ = Vec3::Zero();
  bool have_last_ = false;
  Vec3 n_c_ = Vec3::UnitZ();
  Vec3 last_force_ = Vec3::Zero();
};

/// The registration of controller.type geometric and its fields controller.geometric.*.
ControllerPart geometric_part();

}  // namespace slung
