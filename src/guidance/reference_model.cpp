#include "slung/guidance/reference_model.hpp"

#include <cmath>

#include "slung/core/rk4.hpp"

namespace slung {

ReferenceGains reference_gains(double omega0, double zeta) {
  ReferenceGains g{};
  g.k4 = 4.0 * zeta * omega0;
  g.k3 = (2.0 + 4.0 * zeta * zeta) * omega0 * omega0 / g.k4;
  g.k2 = 4.0 * zeta * omega0 * omega0 * omega0 / (g.k4 * g.k3);
  g.k1 = omega0 * omega0 * omega0 * omega0 / (g.k4 * g.k3 * g.k2);
  return g;
}

Vec3 saturate_norm(const Vec3& vec, double limit) {
  const double norm = vec.norm();
  if (norm <= limit) return vec;
  return vec * (limit / norm);
}

ReferenceModel::ReferenceModel(const ReferenceModelParams& params)
    : params_(params), gains_(reference_gains(params.omega0, params.zeta)) {}

void ReferenceModel::reset(const Vec3& position) {
  state_ = ReferenceSample{};
  state_.r = position;
}

void ReferenceModel::reset(const ReferenceSample& sample) { state_ = sample; }

Vec3 ReferenceModel::snap(const ReferenceSample& s, const Vec3& target) const {
  const Vec3 tau1 = saturate_norm(gains_.k1 * (target - s.r), params_.v_max);  // (55)
  const Vec3 tau2 = saturate_norm(gains_.k2 * (tau1 - s.dr), params_.a_max);   // (56)
  const Vec3 tau3 = saturate_norm(gains_.k3 * (tau2 - s.ddr), params_.j_max);  // (57)
  return gains_.k4 * (tau3 - s.dddr);                                          // (58)
}

namespace {

// the chain's state [r, dr, ddr, dddr] as a vector (for rk4_step)
struct Chain : ReferenceSample {};

// the RK4 stages, fused component by component (no whole-chain temporaries)
Chain rk4_weighted_sum(const Chain& k1, const Chain& k2, const Chain& k3, const Chain& k4) {
  Chain o;
  o.r = k1.r + 2.0 * k2.r + 2.0 * k3.r + k4.r;
  o.dr = k1.dr + 2.0 * k2.dr + 2.0 * k3.dr + k4.dr;
  o.ddr = k1.ddr + 2.0 * k2.ddr + 2.0 * k3.ddr + k4.ddr;
  o.dddr = k1.dddr + 2.0 * k2.dddr + 2.0 * k3.dddr + k4.dddr;
  return o;
}

Chain advance(const Chain& x, const Chain& k, double c) {
  Chain o;
  o.r = x.r + c * k.r;
  o.dr = x.dr + c * k.dr;
  o.ddr = x.ddr + c * k.ddr;
  o.dddr = x.dddr + c * k.dddr;
  return o;
}

// clamp |x| to limit; at the boundary remove the outward parts of the higher derivatives
void clamp_level(Vec3& x, Vec3* higher1, Vec3* higher2, double limit) {
  const double norm = x.norm();
  if (norm <= limit) return;
  const Vec3 dir = x / norm;
  x = limit * dir;
  for (Vec3* h : {higher1, higher2}) {
    if (h == nullptr) continue;
    const double outward = h->dot(dir);
    if (outward > 0.0) *h -= outward * dir;
  }
}

}  // namespace

void ReferenceModel::enforce_limits(ReferenceSample& s) const {
  clamp_level(s.dddr, nullptr, nullptr, params_.j_max);
  clamp_level(s.ddr, &s.dddr, nullptr, params_.a_max);
  clamp_level(s.dr, &s.ddr, &s.dddr, params_.v_max);
}

const ReferenceSample& ReferenceModel::update(const Vec3& target, double dt) {
  if (!(dt > 0.0) || !std::isfinite(dt) || !target.allFinite()) return state_;
  const int n = static_cast<int>(std::ceil(dt / kMaxSubstep - 1e-9));
  const double h = dt / n;
  // RK4 on the chain x' = dr, dr' = ddr, ddr' = dddr, dddr' = u
  const auto deriv = [&](const Chain& s) {
    Chain d;
    d.r = s.dr;
    d.dr = s.ddr;
    d.ddr = s.dddr;
    d.dddr = snap(s, target);
    return d;
  };
  for (int i = 0; i < n; ++i) {
    state_ = rk4_step(Chain{state_}, h, deriv, advance);
    if (params_.strict_limits) enforce_limits(state_);
  }
  return state_;
}

}  // namespace slung
