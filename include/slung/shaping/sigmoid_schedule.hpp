#pragma once
// The sigmoid gain schedule of paper eqs. (66)-(68):
//
//   a_k = |ddr(t_k)| of the shaped reference xi_I, window [a_k, a_{k-1}, ..., a_{k-N}]   (66)
//   p_k = (1 / (N + 1)) #{ i : a_{k-i} < a_t }  in [0, 1]  (docs/model.md, correction 4) (67)
//   S(p_k) = 1 / (1 + exp(-k (p_k - p_c)))                                             (68)

#include <cstddef>
#include <vector>

namespace slung {

struct SigmoidScheduleParams {
  double threshold = 0.05;  ///< a_t [m/s^2]
  double window = 2.0;      ///< N dt [s]: the window holds N + 1 samples
  double k = 30.0;          ///< logistic steepness (paper: 30)
  double p_c = 0.7;         ///< logistic centre (paper: 0.7)
};

/// S(p) of eq. (68).
double logistic(double p, double k, double p_c);

class SigmoidSchedule {
 public:
  SigmoidSchedule(const SigmoidScheduleParams& params, double dt);

  /// Fill the window with hover samples (p = 1).
  void reset();

  /// Push a_k = |ddr| [m/s^2]; returns S(p_k).
  double update(double acceleration_norm);

  double fraction() const { return p_; }
  double gain() const { return gain_; }
  std::size_t window_samples() const { return below_.size(); }

 private:
  SigmoidScheduleParams params_;
  std::vector<unsigned char> below_;
  std::size_t head_ = 0;
  std::size_t count_ = 0;
  double p_ = 1.0;
  double gain_ = 1.0;
};

}  // namespace slung
