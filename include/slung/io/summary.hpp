#pragma once
// The JSON a run writes beside its log: summary.json, and the figures' data that come from
// the scenario's parameters alone.

#include <string>

#include "slung/analysis/metrics.hpp"
#include "slung/sim/scenario.hpp"

namespace slung::io {

/// summary.json content.
std::string summary_json(const Scenario& scenario, const RunMetrics& metrics);

/// The data behind the figures that do not come from a run (Figs. 4, 9, 10, 13), computed
/// with the library from a scenario's parameters, as JSON: the reference-model step with and
/// without saturation, the shapers' impulses and their effect on that step, the sigmoid.
std::string figure_data_json(const Scenario& scenario);

}  // namespace slung::io
