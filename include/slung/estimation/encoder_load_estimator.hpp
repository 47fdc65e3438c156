#pragma once
// The paper's load angles (estimator.type encoders): the two encoders on the gimbal under the
// UAV, as measured (paper Sec. 5.1), and the configured cable and payload.

#include "slung/estimation/load_estimator.hpp"

namespace slung {

class EncoderLoadEstimator final : public CopyableLoadEstimator<EncoderLoadEstimator> {
 public:
  explicit EncoderLoadEstimator(const LoadEstimatorContext& context)
      : length_(context.model.load.length), load_mass_(context.model.load.mass) {}
  void reset() override {}
  /// The measurement's angles unchanged.
  void update(const LoadEstimatorStep& step, Measurement& m, LoadEstimate& e) override {
    (void)step;
    e.load = m.load;
    e.length = length_;
    e.load_mass = load_mass_;
  }
  const char* name() const override { return "encoders"; }

 private:
  double length_, load_mass_;
};

}  // namespace slung
