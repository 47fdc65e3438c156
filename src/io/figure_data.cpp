// Data for the figures that are not a run's log (Figs. 4, 9, 10, 13), computed with the
// library itself so that the plots show what slung does.

#include <cmath>
#include <nlohmann/json.hpp>

#include "slung/io/run_job.hpp"
#include "slung/shaping/swing_damping.hpp"

namespace slung::io {

std::string figure_data_json(const Scenario& s) {
  const Config config = resolve(s);
  const SwingDampingParams& d = config.controller.damping;
  const double dt = config.control_period;
  const Vec3 start = s.initial.position_N;
  Vec3 leg = s.route.waypoints.front() - start;
  if (leg.norm() < 1e-9) leg = Vec3(20.0, 0.0, 0.0);
  const Vec3 u = leg.normalized();
  const double distance = leg.norm();
  const double duration = 3.0 * distance / s.reference.v_max + 20.0;

  // Fig. 4: the reference model with and without the v/a/j saturation; Fig. 10: shaped
  ReferenceModel sat(s.reference);
  ReferenceModelParams lin_params = s.reference;
  lin_params.v_max = lin_params.a_max = lin_params.j_max = 1e12;
  lin_params.strict_limits = false;
  ReferenceModel lin(lin_params);
  sat.reset(start);
  lin.reset(start);
  InputShaper shapers[3] = {
      InputShaper(design_shaper(ShaperType::kZV, d.omega_n, d.zeta), dt),
      InputShaper(design_shaper(ShaperType::kZVD, d.omega_n, d.zeta), dt),
      InputShaper(design_shaper(ShaperType::kEI, d.omega_n, d.zeta, d.ei_tolerance), dt)};
  for (auto& sh : shapers) sh.reset(sat.sample());
  nlohmann::json j, f4, f10;
  const Vec3 target = start + leg;
  for (double t = 0.0; t <= duration + 1e-9; t += dt) {
    const ReferenceSample& a = sat.sample();
    const ReferenceSample& b = lin.sample();
    f4["t"].push_back(t);
    f4["r_sat"].push_back((a.r - start).dot(u));
    f4["dr_sat"].push_back(a.dr.dot(u));
    f4["ddr_sat"].push_back(a.ddr.dot(u));
    f4["dddr_sat"].push_back(a.dddr.dot(u));
    f4["r_lin"].push_back((b.r - start).dot(u));
    f4["dr_lin"].push_back(b.dr.dot(u));
    f4["ddr_lin"].push_back(b.ddr.dot(u));
    f4["dddr_lin"].push_back(b.dddr.dot(u));
    f10["t"].push_back(t);
    f10["nominal"].push_back((a.r - start).dot(u));
    const Vec3 snap = sat.snap(a, target);
    const char* names[3] = {"zv", "zvd", "ei"};
    for (int i = 0; i < 3; ++i)
      f10[names[i]].push_back((shapers[i].update(a, snap).r - start).dot(u));
    sat.update(target, dt);
    lin.update(target, dt);
  }
  j["fig4"] = f4;
  j["fig10"] = f10;
  j["limits"] = {
      {"v_max", s.reference.v_max}, {"a_max", s.reference.a_max}, {"j_max", s.reference.j_max}};
  j["step_distance_m"] = distance;

  // Fig. 9: impulses
  for (ShaperType type : {ShaperType::kZV, ShaperType::kZVD, ShaperType::kEI}) {
    const ShaperImpulses imp = design_shaper(type, d.omega_n, d.zeta, d.ei_tolerance);
    nlohmann::json e;
    for (int i = 0; i < imp.count; ++i) {
      e["t"].push_back(imp.time[static_cast<std::size_t>(i)]);
      e["A"].push_back(imp.amplitude[static_cast<std::size_t>(i)]);
    }
    // the sensitivity curve V(w / w_n)
    for (double ratio = 0.0; ratio <= 2.0 + 1e-9; ratio += 0.01) {
      e["ratio"].push_back(ratio);
      e["V"].push_back(residual_vibration(imp, ratio * d.omega_n, d.zeta));
    }
    j["shapers"][to_string(type)] = e;
  }

  // Fig. 13: the sigmoid
  for (double p = 0.0; p <= 1.0 + 1e-9; p += 0.005) {
    j["sigmoid"]["p"].push_back(p);
    j["sigmoid"]["S"].push_back(logistic(p, d.sigmoid.k, d.sigmoid.p_c));
  }
  j["sigmoid"]["k"] = d.sigmoid.k;
  j["sigmoid"]["p_c"] = d.sigmoid.p_c;

  // the swing's natural frequency (true cable) and the generator's tuning
  j["omega_n_true"] = pendulum_frequency(s.system.gravity, s.system.load.length);
  j["omega_n_tuned"] = d.omega_n;
  j["zeta_tuned"] = d.zeta;
  j["feedback_delay_s"] = d.feedback_delay;
  j["scenario"] = s.name;
  j["slung_version"] = SLUNG_VERSION;
  return j.dump() + "\n";
}

}  // namespace slung::io
