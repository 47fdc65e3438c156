#include "slung/control/open_loop.hpp"

#include <algorithm>

#include "slung/control/flight_controller.hpp"

namespace slung {

Vec3 ForceHistory::at(double time) const {
  if (t.empty()) return Vec3::Zero();
  if (time <= t.front()) return force_N.front();
  if (time >= t.back()) return force_N.back();
  const auto it = std::upper_bound(t.begin(), t.end(), time);
  const std::size_t i = static_cast<std::size_t>(it - t.begin());
  const double a = (time - t[i - 1]) / (t[i] - t[i - 1]);
  return (1.0 - a) * force_N[i - 1] + a * force_N[i];
}

ControlStatus OpenLoopReplay::step(const ControllerInput& input, double dt,
                                   ControllerOutput& output) {
  // the law runs for its errors and estimate only; the replayed force is what flies
  shadow_.step(input, dt, output);
  output.force_N = history_.at(input.t);
  output.status = ControlStatus::kOk;
  return output.status;
}

ControllerPart open_loop_part() {
  return ControllerPart{
      .name = "open_loop",
      .description =
          "replay controller.open_loop_file (Theorem 1 runs beside it, unapplied, for its errors)",
      .feedback = false,
      .fields = nullptr,
      .make = [](const FlightControllerConfig& c) -> std::unique_ptr<Controller> {
        return std::make_unique<OpenLoopReplay>(c.model, c.gains,
                                                c.params.value<ForceHistory>(kOpenLoopKey));
      },
  };
}

}  // namespace slung
