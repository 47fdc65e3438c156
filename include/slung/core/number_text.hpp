#pragma once
// A number as slung's messages and files write it: the shortest text that reads back to the
// same double, with ".0" on a whole number (4.0, 0.25, 1e+06), and .inf, -.inf, .nan as YAML
// spells them.

#include <charconv>
#include <cmath>
#include <string>

namespace slung {

inline std::string number_text(double v) {
  if (std::isinf(v)) return v > 0 ? ".inf" : "-.inf";
  if (std::isnan(v)) return ".nan";
  char buf[32];
  const auto end = std::to_chars(buf, buf + sizeof buf, v).ptr;
  std::string s(buf, end);
  if (s.find_first_of(".eE") == std::string::npos) s += ".0";
  return s;
}

}  // namespace slung
