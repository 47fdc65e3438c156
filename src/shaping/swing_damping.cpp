#include "slung/shaping/swing_damping.hpp"

#include <cmath>
#include <sstream>

namespace slung {

std::optional<DampingMode> parse_damping_mode(const std::string& text) {
  DampingMode m;
  if (text == "none") return m;
  if (text.empty() || text.front() == '+' || text.back() == '+') return std::nullopt;
  std::stringstream ss(text);
  bool any = false;
  for (std::string part; std::getline(ss, part, '+');) {
    any = true;
    std::optional<ShaperType> shaper;
    if (part == "zv")
      shaper = ShaperType::kZV;
    else if (part == "zvd")
      shaper = ShaperType::kZVD;
    else if (part == "ei")
      shaper = ShaperType::kEI;
    if (shaper) {
      if (m.shaper) return std::nullopt;  // two shapers
      m.shaper = shaper;
    } else if (part == "df" && !m.feedback) {
      m.feedback = true;
    } else if (part == "sigmoid" && !m.sigmoid) {
      m.sigmoid = true;
    } else {
      return std::nullopt;
    }
  }
  if (!any || (m.sigmoid && !m.feedback)) return std::nullopt;  // the schedule acts on df
  return m;
}

std::string to_string(const DampingMode& m) {
  std::string out;
  if (m.shaper) out = to_string(*m.shaper);
  if (m.feedback) out += out.empty() ? "df" : "+df";
  if (m.sigmoid) out += "+sigmoid";
  return out.empty() ? "none" : out;
}

void swing_tuning(double length, double load_mass, double damping, double gravity, double& omega_n,
                  double& zeta) {
  omega_n = std::sqrt(gravity / length);
  zeta = damping / (2.0 * load_mass * length * length * omega_n);
}

namespace {

double effective_delay(const SwingDampingParams& p) {
  if (p.feedback_delay > 0.0) return p.feedback_delay;
  return default_feedback_delay(p.omega_n * std::sqrt(1.0 - p.zeta * p.zeta));  // (64)
}

ShaperImpulses effective_shaper(const SwingDampingParams& p) {
  if (!p.mode.shaper) return ShaperImpulses{};  // identity: one impulse of 1 at t = 0
  return design_shaper(*p.mode.shaper, p.omega_n, p.zeta, p.ei_tolerance);
}

}  // namespace

SwingDampingGenerator::SwingDampingGenerator(const SwingDampingParams& params, double dt)
    : params_(params),
      shaper_(effective_shaper(params), dt),
      feedback_filter_(params.feedback_gain, effective_delay(params), params.feedback_length, dt),
      schedule_(params.sigmoid, dt) {}

void SwingDampingGenerator::reset(const ReferenceSample& initial, double phi, double theta) {
  shaper_.reset(initial);
  feedback_filter_.reset(phi, theta);
  schedule_.reset();
  shaped_ = initial;
  feedback_ = params_.mode.feedback ? feedback_filter_.output() : ReferenceSample{};
  gain_ = params_.mode.sigmoid ? schedule_.gain() : 1.0;
  out_ = shaped_;
  out_.r += gain_ * feedback_.r;
}

const ReferenceSample& SwingDampingGenerator::update(const ReferenceSample& nominal,
                                                     const Vec3& snap, double phi, double theta) {
  // xi_I = xi * I (62)
  shaped_ = params_.mode.shaper ? shaper_.update(nominal, snap) : nominal;
  out_ = shaped_;
  if (!params_.mode.feedback) return out_;
  // xi_D (63)-(65) from the measured angles, scheduled by S(p_k) of the shaped reference
  feedback_ = feedback_filter_.update(phi, theta);
  gain_ = params_.mode.sigmoid ? schedule_.update(shaped_.ddr.norm()) : 1.0;
  out_.r += gain_ * feedback_.r;
  out_.dr += gain_ * feedback_.dr;
  out_.ddr += gain_ * feedback_.ddr;
  return out_;
}

}  // namespace slung
