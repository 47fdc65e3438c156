#include "slung/io/compare_job.hpp"

#include <signal.h>

#include <algorithm>
#include <cerrno>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <fstream>
#include <limits>
#include <nlohmann/json.hpp>
#include <optional>

#include "slung/analysis/run_loop.hpp"
#include "slung/io/log_csv.hpp"
#include "slung/io/log_mcap.hpp"
#include "slung/io/run_job.hpp"
#include "slung/io/scenario_yaml.hpp"

namespace slung::io {

namespace {

// a metric's value as printed in a table: "-" when it has none
std::string cell(double v, const char* fmt) {
  if (!std::isfinite(v)) return "-";
  char b[32];
  std::snprintf(b, sizeof b, fmt, v);
  return b;
}

struct Column {
  const char* metric;
  const char* format;
  int width = 9;
};

// the columns of the printed tables and of compare.csv, by metric name (metric_table())
constexpr Column kRunColumns[] = {
    {"tracking_error_mean_m", "%.4f", 10}, {"tracking_error_max_m", "%.4f", 10},
    {"tracking_error_rms_m", "%.4f", 10},  {"final_position_error_m", "%.4f", 10},
    {"swing_peak_deg", "%.2f", 10},        {"swing_rms_deg", "%.2f", 10},
    {"wind_estimate_error_N", "%.4f", 10}, {"wall_time_s", "%.4f", 10},
    {"realtime_factor", "%.0f", 10}};
constexpr Column kCompareColumns[] = {{"swing_peak_deg", "%.2f"},
                                      {"swing_residual_rms_deg", "%.3f"},
                                      {"swing_residual_max_deg", "%.3f"},
                                      {"swing_settle_time_s", "%.1f"},
                                      {"tracking_error_mean_m", "%.4f", 10},
                                      {"tracking_error_max_m", "%.4f", 10},
                                      {"reference_speed_peak_mps", "%.3f"},
                                      {"arrival_lag_s", "%.2f"},
                                      {"oscillation_rms_deg", "%.3f"},
                                      {"swing_band_amplitude_deg", "%.3f"},
                                      {"swing_deflection_deg", "%.2f"}};
constexpr Column kBenchmarkColumns[] = {
    {"nominal_error_mean_m", "%.4f", 10}, {"nominal_error_max_m", "%.3f"},
    {"load_error_mean_m", "%.4f", 10},    {"time_to_goal_s", "%.1f"},
    {"swing_peak_deg", "%.2f"},           {"swing_residual_rms_deg", "%.3f"},
    {"oscillation_rms_deg", "%.3f"},      {"tilt_rms_deg", "%.2f"},
    {"thrust_dev_rms_pct", "%.2f", 10},   {"saturation_time_s", "%.2f"}};
constexpr const char* kCompareKeys[] = {"swing_peak_deg",
                                        "swing_residual_rms_deg",
                                        "swing_residual_max_deg",
                                        "swing_settle_time_s",
                                        "tracking_error_mean_m",
                                        "tracking_error_max_m",
                                        "tracking_error_rms_m",
                                        "final_position_error_m",
                                        "reference_speed_peak_mps",
                                        "arrival_lag_s",
                                        "wind_estimate_error_N",
                                        "swing_rms_deg",
                                        "nominal_error_mean_m",
                                        "nominal_error_max_m",
                                        "load_error_mean_m",
                                        "load_error_max_m",
                                        "time_to_goal_s",
                                        "oscillation_rms_deg",
                                        "swing_deflection_deg",
                                        "swing_band_amplitude_deg",
                                        "swing_band_frequency_rad_s",
                                        "oscillation_slow_rms_deg",
                                        "tilt_rms_deg",
                                        "tilt_max_deg",
                                        "thrust_dev_rms_pct",
                                        "saturation_time_s",
                                        "estimate_error_rms_deg",
                                        "estimate_error_max_deg"};

const MetricInfo& metric(const char* name) {
  const MetricInfo* m = find_metric(name);
  if (m == nullptr) throw std::logic_error(std::string("no metric named ") + name);
  return *m;
}

}  // namespace

std::vector<CompareRun> compare_runs(const Scenario& scenario,
                                     const std::vector<std::string>& modes,
                                     const std::vector<std::string>& controllers,
                                     const std::string& modes_arg,
                                     const std::string& controllers_arg) {
  if (modes.empty()) throw ScenarioError(modes_arg + ": give at least one damping mode");
  for (const auto& name : modes)
    if (!parse_damping_mode(name))
      throw ScenarioError(modes_arg + ": '" + name + "' is not a damping mode (" +
                          damping_mode_grammar() + ")");
  for (const auto& c : controllers)
    if (!is_feedback_controller(c))
      throw ScenarioError(controllers_arg + ": '" + c + "' is not a feedback controller (" +
                          feedback_controller_list() + ")");
  for (std::size_t i = 0; i < modes.size(); ++i)
    for (std::size_t k = i + 1; k < modes.size(); ++k)
      if (modes[i] == modes[k])
        throw ScenarioError(modes_arg + ": '" + modes[i] + "' appears twice");
  for (std::size_t i = 0; i < controllers.size(); ++i)
    for (std::size_t k = i + 1; k < controllers.size(); ++k)
      if (controllers[i] == controllers[k])
        throw ScenarioError(controllers_arg + ": '" + controllers[i] + "' appears twice");
  std::vector<CompareRun> runs;
  auto add = [&](const std::string& c, const std::string& m, const std::string& label) {
    CompareRun r{c, m, label, scenario};
    r.scenario.damping.mode = *parse_damping_mode(m);
    r.scenario.controller_type = c;
    r.scenario.name = scenario.name + "/" + label;
    runs.push_back(std::move(r));
  };
  // without controllers: the scenario's own, in folders named by mode
  if (controllers.empty()) {
    for (const auto& m : modes) add(scenario.controller_type, m, m);
  } else {
    for (const auto& c : controllers)
      for (const auto& m : modes) add(c, m, modes.size() == 1 ? c : c + "/" + m);
  }
  return runs;
}

std::vector<std::pair<std::string, RunMetrics>> run_compare(
    const Scenario& scenario, const std::vector<std::string>& modes,
    const std::filesystem::path& dir, bool write_log, const std::vector<std::string>& controllers,
    const std::function<void(double runs_done)>& progress) {
  std::vector<std::pair<std::string, RunMetrics>> rows;
  const std::vector<CompareRun> runs = compare_runs(scenario, modes, controllers);
  remove_owned(dir, {"compare.csv", "compare.json", "figures"});
  for (const CompareRun& r : runs) {
    const Scenario& s = r.scenario;
    const std::filesystem::path sub = dir / r.label;
    prepare_output_directory(sub);
    const double before = static_cast<double>(rows.size());
    const double duration = s.simulation.duration;
    std::function<void(double)> within;
    if (progress) within = [&](double t) { progress(before + std::min(t / duration, 1.0)); };
    rows.emplace_back(r.label, run_to_directory(s, sub, write_log, {}, within));
    if (progress) progress(static_cast<double>(rows.size()));
  }
  // compare.csv and compare.json: one row per run
  std::string csv = "label,controller,mode,status";
  for (const char* k : kCompareKeys) csv += std::string(",") + k;
  csv += "\n";
  nlohmann::json j;
  j["scenario"] = scenario.name;
  j["slung_version"] = SLUNG_VERSION;
  for (std::size_t i = 0; i < rows.size(); ++i) {
    const auto& [name, m] = rows[i];
    csv += name + "," + runs[i].controller + "," + runs[i].mode + "," + to_string(m.status);
    nlohmann::json row;
    row["label"] = name;
    row["controller"] = runs[i].controller;
    row["mode"] = runs[i].mode;
    row["status"] = to_string(m.status);
    for (const char* k : kCompareKeys) {
      // a run that did not complete: its results are empty / null (as in summary.json)
      const MetricInfo& info = metric(k);
      const double v = m.status == RunStatus::kCompleted || !info.result
                           ? info.get(m)
                           : std::numeric_limits<double>::quiet_NaN();
      char buf[32];
      std::snprintf(buf, sizeof buf, "%.9g", v);
      csv += std::string(",") + (std::isfinite(v) ? buf : "");
      row[k] = std::isfinite(v) ? nlohmann::json(v) : nlohmann::json();
    }
    csv += "\n";
    j["runs"].push_back(row);
  }
  write_file(dir / "compare.csv", csv);
  write_file(dir / "compare.json", j.dump(2) + "\n");
  return rows;
}

namespace {

// a fixed-width table: a name column, then the metric columns; extra(m) appends the rest
template <std::size_t N, typename Extra>
std::string table(const char* first, int first_width, const Column (&columns)[N],
                  const char* extra_heading,
                  const std::vector<std::pair<std::string, RunMetrics>>& rows, Extra&& extra) {
  char line[64];
  std::string out;
  std::snprintf(line, sizeof line, "%-*s", first_width, first);
  out += line;
  for (const Column& c : columns) {
    std::snprintf(line, sizeof line, " %*s", c.width, metric(c.metric).heading);
    out += line;
  }
  out += std::string(extra_heading) + "\n";
  for (const auto& [name, m] : rows) {
    std::snprintf(line, sizeof line, "%-*s", first_width, name.c_str());
    out += line;
    for (const Column& c : columns) {
      // a run that did not complete shows no numbers that could read as a result
      const MetricInfo& info = metric(c.metric);
      const double v = m.status == RunStatus::kCompleted || !info.result
                           ? info.get(m)
                           : std::numeric_limits<double>::quiet_NaN();
      std::snprintf(line, sizeof line, " %*s", c.width, cell(v, c.format).c_str());
      out += line;
    }
    out += extra(m) + "\n";
  }
  return out;
}

}  // namespace

std::string compare_table(const std::vector<std::pair<std::string, RunMetrics>>& rows) {
  const RunMetrics* none = nullptr;
  // against a completed none only, and for completed runs only (a failed run's metrics are
  // shown as -, and no ratio may be made of them)
  for (const auto& [name, m] : rows)
    if (name == "none" && m.status == RunStatus::kCompleted) none = &m;
  return table(
      "mode", 16, kCompareColumns, "  resid/none_%  status", rows, [&](const RunMetrics& m) {
        const double ratio = none != nullptr && m.status == RunStatus::kCompleted
                                 ? 100.0 * m.swing_residual_rms_deg / none->swing_residual_rms_deg
                                 : std::numeric_limits<double>::quiet_NaN();
        char line[64];
        std::snprintf(line, sizeof line, " %13s  %s", cell(ratio, "%.2f").c_str(),
                      to_string(m.status));
        return std::string(line);
      });
}

std::string benchmark_table(const std::vector<std::pair<std::string, RunMetrics>>& rows) {
  int width = 16;
  for (const auto& [name, m] : rows) width = std::max(width, static_cast<int>(name.size()) + 2);
  return table("controller", width, kBenchmarkColumns, "  status", rows,
               [](const RunMetrics& m) { return std::string("  ") + to_string(m.status); });
}

std::string metrics_table(const std::vector<std::pair<std::string, RunMetrics>>& rows) {
  return table("scenario", 22, kRunColumns, "  status", rows,
               [](const RunMetrics& m) { return std::string("  ") + to_string(m.status); });
}

}  // namespace slung::io
