#pragma once
// A scenario checked as a whole before it is resolved: what the loader's field-by-field
// ranges cannot see (one field against another, the registered parts, what resolve() will
// derive) and the physical values a scenario built in C++ may hold. Not a real-time path.

#include <string>

#include "slung/sim/scenario.hpp"

namespace slung {

/// "" when the scenario can be resolved and flown, else what is wrong, in one line naming
/// the field, its value and what is allowed (the first problem found). io::load_scenario()
/// runs it after its own checks of each field; code that builds a Scenario itself should
/// call it before resolve() (resolve() and the Simulator do not).
std::string validate(const Scenario& scenario);

}  // namespace slung
