#pragma once
// Input shapers applied to the whole reference (r, dr, ddr, dddr), paper Sec. 6, eq. (62):
//
//   xi_I(t) = sum_i A_i xi(t - t_i)                                                 (62)
//
// ZV of eqs. (59)-(61): t = [0, pi/w_d], A = [1, K] / (1 + K), K = exp(-zeta pi / sqrt(1 -
// zeta^2)). ZVD: t = [0, pi/w_d, 2 pi/w_d], A = [1, 2K, K^2] / (1 + K)^2 (zero vibration and zero
// derivative with respect to frequency at w_d).
// EI (extra-insensitive, tolerance V): t = [0, pi/w_d, 2 pi/w_d], A proportional to
// [(1+V)/4, (1-V)/2 K, (1+V)/4 K^2]: the undamped EI shaper, weighted by the decay K like ZVD;
// it leaves residual vibration V at w_d and none at two frequencies around it.
// w_d = w_n sqrt(1 - zeta^2); for the pendulum w_n = sqrt(g / L) (after eq. (61)).
//
// The convolution is exact: the delay line keeps every control-step sample of
// (r, dr, ddr, dddr, snap), and a delay that is not a whole number of steps is evaluated by
// the Taylor expansion of the reference model's own derivatives to 4th order.

#include <array>
#include <cstddef>
#include <vector>

#include "slung/core/types.hpp"
#include "slung/guidance/reference_model.hpp"

namespace slung {

enum class ShaperType : unsigned char { kZV, kZVD, kEI };
const char* to_string(ShaperType type);

/// Impulse times [s] (the first is 0) and amplitudes (summing to 1).
struct ShaperImpulses {
  int count = 1;
  std::array<double, 4> time{0.0, 0.0, 0.0, 0.0};
  std::array<double, 4> amplitude{1.0, 0.0, 0.0, 0.0};
  double duration() const { return time[static_cast<std::size_t>(count - 1)]; }
};

/// Design a shaper for natural frequency omega_n [rad/s] and damping ratio zeta in [0, 1).
/// ei_tolerance: the residual vibration V the EI shaper accepts at omega_n (0.05 = 5 %).
ShaperImpulses design_shaper(ShaperType type, double omega_n, double zeta,
                             double ei_tolerance = 0.05);

/// Residual vibration ratio of a shaped move for a mode (omega [rad/s], zeta): the closed
/// form V = exp(-zeta w t_N) |sum A_i exp(zeta w t_i) exp(j w_d t_i)|. 1 = unshaped.
double residual_vibration(const ShaperImpulses& shaper, double omega, double zeta);

/// Sample of the reference plus its 4th derivative (snap), what the delay line stores.
struct ReferenceHistorySample {
  ReferenceSample s;
  Vec3 snap = Vec3::Zero();
};

class InputShaper {
 public:
  /// dt: the control period [s]. The ring buffer is allocated here, once, for the longer of
  /// the impulses' duration and max_duration [s] (what retune() may ask for).
  InputShaper(const ShaperImpulses& impulses, double dt, double max_duration = 0.0);

  /// New impulses in flight (a retuned swing frequency), cross-faded from the old ones over
  /// blend_time [s] (smoothstep; 0 = at once). The history is kept. False, and nothing
  /// changed, if they last longer than the ring holds, or while an earlier cross-fade runs
  /// (unless blend_time is 0: at once always applies).
  bool retune(const ShaperImpulses& impulses, double blend_time);
  /// A retune's cross-fade is under way.
  bool fading() const { return fade_ < 1.0; }

  /// Fill the history with a reference at rest (or any constant sample).
  void reset(const ReferenceSample& initial);

  /// Push the newest unshaped sample (with its snap) and return the shaped one.
  const ReferenceSample& update(const ReferenceSample& unshaped, const Vec3& snap);

  const ShaperImpulses& impulses() const { return impulses_; }
  /// The longest impulse duration the ring holds [s].
  double max_duration() const { return static_cast<double>(ring_.size() - 2) * dt_; }
  const ReferenceSample& output() const { return out_; }

 private:
  ReferenceSample delayed(double delay) const;
  void convolve(const ShaperImpulses& impulses, double weight);

  ShaperImpulses impulses_;
  ShaperImpulses previous_;  // the impulses faded out after a retune
  double fade_ = 1.0;        // progress of the cross-fade in [0, 1]
  double fade_step_ = 1.0;
  double dt_;
  std::vector<ReferenceHistorySample> ring_;
  std::size_t head_ = 0;    // index of the newest sample
  std::size_t filled_ = 0;  // samples pushed since reset (saturates at ring size)
  ReferenceHistorySample initial_;
  ReferenceSample out_;
};

}  // namespace slung
