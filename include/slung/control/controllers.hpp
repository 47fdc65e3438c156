#pragma once
// Every position controller slung flies, by name, and the parameters of all of them (the
// paper's Theorem 1 and the baselines of docs/benchmarks.md).

#include <optional>
#include <string>
#include <vector>

#include "slung/control/ardupilot_slung.hpp"
#include "slung/control/cascade_pid.hpp"
#include "slung/control/controller.hpp"
#include "slung/control/geometric.hpp"
#include "slung/control/lqr.hpp"

namespace slung {

/// The baselines' parameters (controller.pid.*, controller.ardupilot_slung.*, ...).
struct BaselineGains {
  CascadeGains pid;  ///< also the position controller under ardupilot_slung
  ArduPilotSlungParams ardupilot_slung;
  GeometricGains geometric;
  LqrWeights lqr;
};

/// The names of controller.type, in the order of ControllerType.
const std::vector<std::string>& controller_type_names();
/// The type of a name, or nullopt.
std::optional<ControllerType> parse_controller_type(const std::string& name);
/// The type of a name if it is a feedback controller (every type but open_loop), or nullopt.
std::optional<ControllerType> parse_feedback_controller(const std::string& name);
/// "backstepping, pid, ..." : the feedback controllers, for messages and help.
const std::string& feedback_controller_list();

}  // namespace slung
