#include "slung/shaping/swing_damping.hpp"

#include <cmath>
#include <sstream>

#include "slung/core/math.hpp"
#include "slung/model/params.hpp"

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
    } else if (part == "dfm" && !m.feedback) {
      m.feedback = m.motion = true;
    } else if (part == "sigmoid" && !m.sigmoid) {
      m.sigmoid = true;
    } else {
      return std::nullopt;
    }
  }
  // the schedule acts on df; dfm stays on in motion and takes none
  if (!any || (m.sigmoid && (!m.feedback || m.motion))) return std::nullopt;
  return m;
}

std::string to_string(const DampingMode& m) {
  std::string out;
  if (m.shaper) out = to_string(*m.shaper);
  if (m.feedback) out += std::string(out.empty() ? "" : "+") + (m.motion ? "dfm" : "df");
  if (m.sigmoid) out += "+sigmoid";
  return out.empty() ? "none" : out;
}

const std::vector<std::string>& damping_mode_names() {
  static const std::vector<std::string> names = [] {
    std::vector<std::string> out;
    const std::optional<ShaperType> shapers[] = {std::nullopt, ShaperType::kZV, ShaperType::kZVD,
                                                 ShaperType::kEI};
    // shaper only, with df, with df + sigmoid, with dfm
    for (int parts = 0; parts < 4; ++parts)
      for (const auto& shaper : shapers) {
        const DampingMode m{shaper, parts >= 1, parts == 2, parts == 3};
        out.push_back(to_string(m));
      }
    return out;
  }();
  return names;
}

const char* damping_mode_grammar() {
  return "none, or parts joined by '+' in any order: at most one input shaper (zv, zvd, ei), "
         "df (delayed feedback), sigmoid (the schedule on df; needs df), dfm (delayed "
         "feedback on the oscillation about the quasi-static angle, on in motion; instead of "
         "df, without sigmoid)";
}

double swing_damping_ratio(double length, double load_mass, double damping, double omega_n) {
  return damping / (2.0 * load_mass * length * length * omega_n);
}

void swing_tuning(double length, double load_mass, double damping, double gravity, double& omega_n,
                  double& zeta) {
  omega_n = pendulum_frequency(gravity, length);
  zeta = swing_damping_ratio(length, load_mass, damping, omega_n);
}

double effective_feedback_delay(const SwingDampingParams& p) {
  if (p.feedback_delay > 0.0) return p.feedback_delay;
  return tuned_feedback_delay(p.omega_n, p.zeta);
}

double tuned_feedback_delay(double omega_n, double zeta) {
  return default_feedback_delay(omega_n * std::sqrt(1.0 - zeta * zeta));  // (64)
}

Vec2 quasi_static_direction(const Vec3& a, double gravity) {
  const Vec3 apparent = gravity * Vec3::UnitZ() - a;
  const double norm = apparent.norm();
  if (!(norm > 1e-9) || !apparent.allFinite()) return Vec2::Zero();
  const Vec3 n = apparent / norm;
  // (sin theta, -sin phi) with theta = asin(n_x), phi = atan2(-n_y, n_z) (load_angles())
  const double phi = std::atan2(-n.y(), n.z());
  return Vec2(n.x(), -std::sin(phi));
}

namespace {

ShaperImpulses shaper_for(const SwingDampingParams& p, ShaperType type) {
  return design_shaper(type, p.omega_n, p.zeta, p.ei_tolerance);
}

int index_of(ShaperType type) { return static_cast<int>(type); }

// r, dr, ddr of a feedback offset, weighted, onto a reference sample
void add_offset(ReferenceSample& to, double weight, const ReferenceSample& offset) {
  if (weight == 0.0) return;
  to.r += weight * offset.r;
  to.dr += weight * offset.dr;
  to.ddr += weight * offset.ddr;
}

// move a blend progress towards its target by one step
double ramp(double value, bool on, double step) {
  return on ? std::min(1.0, value + step) : std::max(0.0, value - step);
}

}  // namespace

// how much longer than at the tuning the delays may grow for a cable max_factor times longer
// (the period grows as sqrt(L); 10 % for the damping's change of the frequency)
double delay_capacity(double max_factor) { return 1.1 * std::sqrt(std::max(max_factor, 1.0)); }

SwingDampingGenerator::SwingDampingGenerator(const SwingDampingParams& params, double dt)
    : params_(params),
      initial_(params),
      max_length_(params.max_retune_factor * params.tuning_length),
      mode_(params.mode),
      dt_(dt),
      shapers_{InputShaper(shaper_for(params, ShaperType::kZV), dt,
                           delay_capacity(params.max_retune_factor) *
                               shaper_for(params, ShaperType::kZV).duration()),
               InputShaper(shaper_for(params, ShaperType::kZVD), dt,
                           delay_capacity(params.max_retune_factor) *
                               shaper_for(params, ShaperType::kZVD).duration()),
               InputShaper(shaper_for(params, ShaperType::kEI), dt,
                           delay_capacity(params.max_retune_factor) *
                               shaper_for(params, ShaperType::kEI).duration())},
      feedback_filter_(params.feedback_gain, effective_feedback_delay(params),
                       params.feedback_length, dt, params.feedback_smoothing,
                       delay_capacity(params.max_retune_factor) * effective_feedback_delay(params)),
      motion_filter_(params.feedback_gain, effective_feedback_delay(params), params.feedback_length,
                     dt, params.feedback_smoothing,
                     delay_capacity(params.max_retune_factor) * effective_feedback_delay(params)),
      schedule_(params.sigmoid, dt),
      washout_alpha_(params.motion_washout > 0.0
                         ? params.motion_washout / (params.motion_washout + dt)
                         : 0.0) {}

bool SwingDampingGenerator::retune(double length, double load_mass, bool blend) {
  // within the range the delay lines were sized for (both ways round)
  const double min_length = initial_.tuning_length / std::max(initial_.max_retune_factor, 1.0);
  if (!std::isfinite(length) || !(length >= min_length * (1.0 - 1e-9)) ||
      length > max_length_ * (1.0 + 1e-9) || !std::isfinite(load_mass) || !(load_mass > 0.0))
    return false;
  SwingDampingParams p = params_;
  p.tuning_length = length;
  p.tuning_mass = load_mass;
  p.omega_n = pendulum_frequency(p.gravity, length);
  p.zeta = std::min(swing_damping_ratio(length, load_mass, p.cable_damping, p.omega_n), 0.9);
  p.feedback_delay = tuned_feedback_delay(p.omega_n, p.zeta);
  p.feedback_length = length;
  const double blend_time = blend ? params_.switch_time : 0.0;
  InputShaper* shaper[kShapers] = {&shapers_[0], &shapers_[1], &shapers_[2]};
  const ShaperType types[kShapers] = {ShaperType::kZV, ShaperType::kZVD, ShaperType::kEI};
  // all or nothing: check that every part holds the new delays first
  for (int i = 0; i < kShapers; ++i)
    if (shaper_for(p, types[i]).duration() > shaper[i]->max_duration() ||
        (blend && shaper[i]->fading()))
      return false;
  for (const DelayedFeedback* f : {&feedback_filter_, &motion_filter_})
    if (p.feedback_delay > f->max_delay() || p.feedback_delay < f->min_delay() ||
        (blend && f->fading()))
      return false;
  for (int i = 0; i < kShapers; ++i)
    if (!shaper[i]->retune(shaper_for(p, types[i]), blend_time)) return false;
  if (!feedback_filter_.retune(p.feedback_delay, p.feedback_length, blend_time) ||
      !motion_filter_.retune(p.feedback_delay, p.feedback_length, blend_time))
    return false;
  params_ = p;
  return true;
}

void SwingDampingGenerator::restore_tuning() {
  const ShaperType types[kShapers] = {ShaperType::kZV, ShaperType::kZVD, ShaperType::kEI};
  for (int i = 0; i < kShapers; ++i) (void)shapers_[i].retune(shaper_for(initial_, types[i]), 0.0);
  const double delay = effective_feedback_delay(initial_);
  (void)feedback_filter_.retune(delay, initial_.feedback_length, 0.0);
  (void)motion_filter_.retune(delay, initial_.feedback_length, 0.0);
  params_ = initial_;
}

const ShaperImpulses& SwingDampingGenerator::impulses(ShaperType type) const {
  return shapers_[index_of(type)].impulses();
}

void SwingDampingGenerator::set_mode(const DampingMode& mode) {
  mode_ = mode;
  if (params_.switch_time <= 0.0) finish_blends();
}

void SwingDampingGenerator::finish_blends() {
  for (int i = 0; i < kShapers; ++i)
    blend_shaper_[i] = mode_.shaper && index_of(*mode_.shaper) == i ? 1.0 : 0.0;
  blend_feedback_ = mode_.feedback && !mode_.motion ? 1.0 : 0.0;
  blend_motion_ = mode_.motion ? 1.0 : 0.0;
  blend_sigmoid_ = mode_.sigmoid ? 1.0 : 0.0;
}

void SwingDampingGenerator::reset(const ReferenceSample& initial, double phi, double theta) {
  for (auto& s : shapers_) s.reset(initial);
  feedback_filter_.reset(phi, theta);
  // dfm starts with no oscillation: the washout takes the initial swing as its drift
  osc_previous_ =
      Vec2(std::sin(theta), -std::sin(phi)) - quasi_static_direction(initial.ddr, params_.gravity);
  if (!osc_previous_.allFinite()) osc_previous_.setZero();
  washed_.setZero();
  motion_filter_.reset_direction(washed_);
  schedule_.reset();
  // the configured mode is fully on from the start
  mode_ = params_.mode;
  feedback_available_ = true;
  finish_blends();
  shaped_ = initial;
  feedback_ = feedback_filter_.output();
  const double g = blend_sigmoid_ * schedule_.gain() + (1.0 - blend_sigmoid_);
  gain_ = blend_feedback_ * g + blend_motion_;
  out_ = shaped_;
  out_.r += blend_feedback_ * g * feedback_.r;
}

const ReferenceSample& SwingDampingGenerator::update(const ReferenceSample& nominal,
                                                     const Vec3& snap, double phi, double theta) {
  // blend progress towards the current mode
  const double step = params_.switch_time > 0.0 ? dt_ / params_.switch_time : 1.0;
  for (int i = 0; i < kShapers; ++i)
    blend_shaper_[i] = ramp(blend_shaper_[i], mode_.shaper && index_of(*mode_.shaper) == i, step);
  blend_feedback_ =
      ramp(blend_feedback_, mode_.feedback && !mode_.motion && feedback_available_, step);
  blend_motion_ = ramp(blend_motion_, mode_.motion && feedback_available_, step);
  blend_sigmoid_ = ramp(blend_sigmoid_, mode_.sigmoid, step);

  // xi_I = xi * I (62); every shaper runs so that a switch finds its history full
  shaped_ = nominal;
  for (int i = 0; i < kShapers; ++i) {
    const ReferenceSample& si = shapers_[i].update(nominal, snap);
    const double w = smoothstep(blend_shaper_[i]);
    if (w == 0.0) continue;
    shaped_.r += w * (si.r - nominal.r);
    shaped_.dr += w * (si.dr - nominal.dr);
    shaped_.ddr += w * (si.ddr - nominal.ddr);
    shaped_.dddr += w * (si.dddr - nominal.dddr);
  }
  // xi_D (63)-(65) from the measured angles, scheduled by S(p_k) of the shaped reference
  feedback_ = feedback_filter_.update(phi, theta);
  const double S = schedule_.update(shaped_.ddr.norm());
  const double ws = smoothstep(blend_sigmoid_);
  const double w_df = feedback_scale_ * smoothstep(blend_feedback_) * (ws * S + (1.0 - ws));
  // dfm: the same feedback of the oscillating part, o_k = s_k - s_qs(ddr_k), washed out of
  // its drift by a first-order high-pass, w_k = a (w_{k-1} + o_k - o_{k-1}); always on
  const Vec2 o = std::isfinite(phi) && std::isfinite(theta)
                     ? Vec2(Vec2(std::sin(theta), -std::sin(phi)) -
                            quasi_static_direction(shaped_.ddr, params_.gravity))
                     : osc_previous_;
  washed_ = washout_alpha_ * (washed_ + o - osc_previous_);
  osc_previous_ = o;
  const ReferenceSample& motion = motion_filter_.update_direction(washed_);
  const double w_dfm = feedback_scale_ * smoothstep(blend_motion_);
  gain_ = w_df + w_dfm;
  out_ = shaped_;
  add_offset(out_, w_df, feedback_);
  add_offset(out_, w_dfm, motion);
  if (w_dfm != 0.0 && w_df == 0.0) feedback_ = motion;  // xi_D as logged: what is fed back
  return out_;
}

bool SwingDampingGenerator::set_feedback(double gain, double delay) {
  DelayedFeedback df = feedback_filter_, dfm = motion_filter_;
  if (!df.set_gain_and_delay(gain, delay) || !dfm.set_gain_and_delay(gain, delay)) return false;
  feedback_filter_ = std::move(df);
  motion_filter_ = std::move(dfm);
  params_.feedback_gain = gain;
  params_.feedback_delay = delay;
  return true;
}

void SwingDampingGenerator::visit_state(StateVisitor& v) {
  if (blend_feedback_ > 0.0 || (mode_.feedback && !mode_.motion)) {
    const StateVisitor::Scope df(v, "df.");
    feedback_filter_.visit_state(v);
  }
  if (blend_motion_ > 0.0 || mode_.motion) {
    const StateVisitor::Scope dfm(v, "dfm.");
    v("washout_input", osc_previous_);
    v("washout_output", washed_);
    motion_filter_.visit_state(v);
  }
}

}  // namespace slung
