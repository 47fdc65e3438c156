#include "slung/control/controllers.hpp"

namespace slung {

namespace {
constexpr ControllerType kTypes[] = {ControllerType::kBackstepping, ControllerType::kOpenLoop,
                                     ControllerType::kPid,          ControllerType::kArduPilotSlung,
                                     ControllerType::kGeometric,    ControllerType::kLqr};
}

const char* to_string(ControllerType type) {
  switch (type) {
    case ControllerType::kBackstepping:
      return "backstepping";
    case ControllerType::kOpenLoop:
      return "open_loop";
    case ControllerType::kPid:
      return "pid";
    case ControllerType::kArduPilotSlung:
      return "ardupilot_slung";
    case ControllerType::kGeometric:
      return "geometric";
    case ControllerType::kLqr:
      return "lqr";
  }
  return "unknown";
}

const std::vector<std::string>& controller_type_names() {
  static const std::vector<std::string> names = [] {
    std::vector<std::string> v;
    for (ControllerType t : kTypes) v.emplace_back(to_string(t));
    return v;
  }();
  return names;
}

std::optional<ControllerType> parse_controller_type(const std::string& name) {
  for (ControllerType t : kTypes)
    if (name == to_string(t)) return t;
  return std::nullopt;
}

std::optional<ControllerType> parse_feedback_controller(const std::string& name) {
  const auto t = parse_controller_type(name);
  if (!t || *t == ControllerType::kOpenLoop) return std::nullopt;
  return t;
}

const std::string& feedback_controller_list() {
  static const std::string list = [] {
    std::string s;
    for (ControllerType t : kTypes)
      if (t != ControllerType::kOpenLoop) s += (s.empty() ? "" : ", ") + std::string(to_string(t));
    return s;
  }();
  return list;
}

}  // namespace slung
