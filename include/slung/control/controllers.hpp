#pragma once
// Every position controller slung flies, by name: the paper's Theorem 1, the open-loop
// replay and the baselines of docs/benchmarks.md, each registered in controllers.cpp.

#include <string>
#include <vector>

#include "slung/control/controller.hpp"

namespace slung {

/// The names of controller.type, in registration order.
std::vector<std::string> controller_type_names();
/// Whether a name is a registered controller / a registered feedback controller.
bool is_controller(const std::string& name);
bool is_feedback_controller(const std::string& name);
/// "backstepping, pid, ..." : the feedback controllers, for messages and help.
std::string feedback_controller_list();

}  // namespace slung
