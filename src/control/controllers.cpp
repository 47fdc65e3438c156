#include "slung/control/controllers.hpp"

#include "slung/control/ardupilot_slung.hpp"
#include "slung/control/backstepping.hpp"
#include "slung/control/cascade_pid.hpp"
#include "slung/control/flight_controller.hpp"
#include "slung/control/geometric.hpp"
#include "slung/control/lqr.hpp"
#include "slung/control/open_loop.hpp"
#include "slung/core/part_registry.hpp"

namespace slung {
namespace {

PartRegistry<ControllerPart>& registry() {
  // the registration lines: one a part, each part's own function beside its class
  static PartRegistry<ControllerPart> r(
      "controller", {backstepping_part(), open_loop_part(), pid_part(), ardupilot_slung_part(),
                     geometric_part(), lqr_part()});
  return r;
}

}  // namespace

const std::vector<ControllerPart>& controller_parts() { return registry().parts(); }
void register_controller(ControllerPart part) { registry().add(std::move(part)); }
const ControllerPart* find_controller(const std::string& name) { return registry().find(name); }
std::size_t controller_generation() { return registry().generation(); }

std::vector<std::string> controller_type_names() {
  std::vector<std::string> v;
  for (const auto& p : controller_parts()) v.push_back(p.name);
  return v;
}

bool is_controller(const std::string& name) { return find_controller(name) != nullptr; }

bool is_feedback_controller(const std::string& name) {
  const ControllerPart* p = find_controller(name);
  return p && p->feedback;
}

std::string feedback_controller_list() {
  std::string s;
  for (const auto& p : controller_parts())
    if (p.feedback) s += (s.empty() ? "" : ", ") + p.name;
  return s;
}

}  // namespace slung
