#pragma once
// Open-loop force replay: F(t) from a recorded history, no feedback. Theorem 1 still runs
// beside it, unapplied, so that the log reports its errors and wind estimate.

#include <string>
#include <vector>

#include "slung/control/controller.hpp"

namespace slung {

/// A force history F(t) [N] (NED), linearly interpolated, held outside its span.
struct ForceHistory {
  std::vector<double> t;  ///< [s], increasing
  std::vector<Vec3> force_N;
  std::string source;  ///< where it was read from
  Vec3 at(double time) const;
};

class OpenLoopReplay final : public Controller {
 public:
  OpenLoopReplay(const SlungParams& model, const BacksteppingGains& gains,
                 const ForceHistory& history)
      : shadow_(model, gains), history_(history) {}
  void start(const ControllerInput& initial) override { shadow_.start(initial); }
  ControlStatus step(const ControllerInput& input, double dt, ControllerOutput& output) override;
  const char* name() const override { return "open_loop"; }

 private:
  BacksteppingLaw shadow_;
  ForceHistory history_;
};

}  // namespace slung
