#pragma once
// Scenario files: YAML -> slung::Scenario, with every field validated once. Errors name the
// field, the value and the allowed range, in one line (ScenarioError).

#include <filesystem>
#include <stdexcept>
#include <string>
#include <vector>

#include "slung/io/printable.hpp"
#include "slung/sim/config.hpp"
#include "slung/sim/scenario.hpp"

namespace slung::io {

/// A scenario could not be read, or a field is invalid. what() is one line.
class ScenarioError : public std::runtime_error {
 public:
  /// what() is `what` with its control characters escaped (io/printable.hpp)
  explicit ScenarioError(const std::string& what) : std::runtime_error(printable(what)) {}
};

/// One documented scenario field (for --help, `slung fields` and docs/scenarios.md).
struct FieldInfo {
  std::string path;          ///< dotted YAML path, e.g. "load.mass"
  std::string type;          ///< "number", "3-vector", ...
  std::string unit;          ///< SI unit or "-"
  std::string range;         ///< allowed values, human readable
  std::string default_text;  ///< the built-in default
  std::string description;
};

/// Every field a scenario may set, in document order.
const std::vector<FieldInfo>& scenario_fields();

/// Parse YAML text (the file's content), then apply `--set path=value` overrides
/// (value in YAML syntax: 3.8, [1.5,-1,0], zvd). `source` names the text in errors.
Scenario parse_scenario(const std::string& yaml_text, const std::vector<std::string>& overrides,
                        const std::string& source, const std::string& default_name = "scenario");

/// As above, with relative file references (controller.open_loop_file) resolved in base_dir.
Scenario parse_scenario(const std::string& yaml_text, const std::vector<std::string>& overrides,
                        const std::string& source, const std::string& default_name,
                        const std::filesystem::path& base_dir);

/// A scenario file's text: a regular file of at most 4 MiB; throws ScenarioError.
std::string read_scenario_text(const std::filesystem::path& file);

/// Read and parse a scenario file; the scenario name defaults to the file's stem.
Scenario load_scenario(const std::filesystem::path& file,
                       const std::vector<std::string>& overrides = {});

/// The effective scenario as YAML that parse_scenario() reads back to the same Scenario: as
/// written, auto values as `auto` (so a changed cable re-derives them on the next run).
std::string scenario_to_yaml(const Scenario& scenario);

/// What resolve() derived (the auto values, the thrust scaling, the step sizes), as YAML for
/// reading (resolved.yaml); not a scenario.
std::string resolved_to_yaml(const Config& config);

}  // namespace slung::io
