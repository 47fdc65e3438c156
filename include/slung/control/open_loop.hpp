#pragma once
// Open-loop force replay: F(t) from a recorded history, no feedback. Theorem 1 still runs
// beside it, unapplied, so that the log reports its tracking errors; its wind estimate is
// off (rho = 0), as with no feedback applied it would integrate the tracking error without
// bound and end a valid replay at the wind-estimate divergence bound.

#include <string>
#include <vector>

#include "slung/control/backstepping.hpp"
#include "slung/control/controller.hpp"

namespace slung {

/// The key of the replayed ForceHistory in FlightControllerConfig::params.
inline constexpr const char* kOpenLoopKey = "open_loop";

/// A force history F(t) [N] (NED), linearly interpolated, held outside its span.
struct ForceHistory {
  std::vector<double> t;  ///< [s], increasing
  std::vector<Vec3> force_N;
  std::string source;  ///< where it was read from
  Vec3 at(double time) const;
};

class OpenLoopReplay final : public CopyableController<OpenLoopReplay> {
 public:
  OpenLoopReplay(const SlungParams& model, const BacksteppingGains& gains,
                 const ForceHistory& history)
      : shadow_(model, without_wind_estimate(gains)), history_(history) {}
  void start(const ControllerInput& initial) override { shadow_.start(initial); }
  ControlStatus step(const ControllerInput& input, double dt, ControllerOutput& output) override;
  const char* name() const override { return "open_loop"; }
  void visit_state(StateVisitor& v) override { shadow_.visit_state(v); }

 private:
  static BacksteppingGains without_wind_estimate(BacksteppingGains gains) {
    gains.rho = 0.0;
    return gains;
  }
  BacksteppingLaw shadow_;
  ForceHistory history_;
};

/// The registration of the replay (controller.type open_loop; its history is
/// FlightControllerConfig::params under kOpenLoopKey).
ControllerPart open_loop_part();

}  // namespace slung
