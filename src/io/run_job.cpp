#include "slung/io/run_job.hpp"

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

#include "slung/io/log_csv.hpp"
#include "slung/io/log_mcap.hpp"
#include "slung/io/scenario_yaml.hpp"

namespace slung::io {
namespace {

void write_text(const std::filesystem::path& file, const std::string& text) {
  write_file(file, text);
}

}  // namespace

std::string safe_file_name(const std::string& name) {
  std::string out = name;
  for (char& c : out) {
    const bool ok = (c >= 'a' && c <= 'z') || (c >= 'A' && c <= 'Z') || (c >= '0' && c <= '9') ||
                    c == '.' || c == '_' || c == '-' || c == '+';
    if (!ok) c = '_';
  }
  if (out.empty() || out == "." || out == "..") return std::string(1, '_');
  return out;
}

void prepare_output_directory(const std::filesystem::path& dir) {
  std::error_code ec;
  std::filesystem::create_directories(dir, ec);
  if (ec)
    throw OutputError(dir.string() + ": cannot create the output directory (" + ec.message() + ")");
  if (!std::filesystem::is_directory(dir, ec))
    throw OutputError(dir.string() + ": the output path exists and is not a directory");
  const std::filesystem::path probe = dir / ".slung-write-test";
  std::FILE* f = std::fopen(probe.c_str(), "wb");
  if (f == nullptr)
    throw OutputError(dir.string() + ": the output directory is not writable (" +
                      std::strerror(errno) + ")");
  std::fclose(f);
  std::filesystem::remove(probe, ec);
  // the temporaries of a command that was killed before it could remove them
  // (NAME.tmp-PID, io/atomic_file.hpp), whose process is gone: a later run leaves none
  for (const auto& entry : std::filesystem::directory_iterator(dir, ec)) {
    const std::string name = entry.path().filename().string();
    const auto at = name.rfind(".tmp-");
    if (at == std::string::npos || at + 5 >= name.size()) continue;
    const std::string pid_text = name.substr(at + 5);
    if (!std::all_of(pid_text.begin(), pid_text.end(),
                     [](char c) { return c >= '0' && c <= '9'; }) ||
        pid_text.size() > 9)
      continue;
    const auto pid = static_cast<pid_t>(std::stol(pid_text));
    if (pid > 0 && ::kill(pid, 0) != 0 && errno == ESRCH && entry.is_regular_file(ec))
      std::filesystem::remove(entry.path(), ec);
  }
}

std::string LogFormat::files() const {
  std::string out;
  if (csv) out += "log.csv,";
  if (mat) out += "log.mat,";
  if (mcap) out += "log.mcap,";
  return out;
}

LogFormat parse_log_format(const std::string& text) {
  LogFormat f;
  f.csv = false;
  std::size_t start = 0;
  while (start <= text.size()) {
    const std::size_t comma = std::min(text.find(',', start), text.size());
    const std::string item = text.substr(start, comma - start);
    if (item == "csv")
      f.csv = true;
    else if (item == "mat")
      f.mat = true;
    else if (item == "mcap")
      f.mcap = true;
    else if (item == "both")
      f.csv = f.mat = true;
    else
      throw ScenarioError("--format " + text + ": '" + item +
                          "' is not a log format (a comma list of csv, mat, mcap; or both)");
    start = comma + 1;
  }
  if (f.mat && !mat_export_available())
    throw OutputError("--format " + text +
                      ": this slung was built without libmatio (install libmatio-dev and rebuild)");
  return f;
}

double estimated_log_bytes(const Scenario& scenario, LogFormat f) {
  const Config config = resolve(scenario);
  const double rows = static_cast<double>(config.steps) + 1.0;
  const double cols = static_cast<double>(log_columns().size());
  double bytes = 0.0;
  if (f.csv) bytes += rows * cols * 16.0;
  if (f.mat) bytes += rows * cols * 8.0;
  // mcap: the row, the frames and the scene (5.1 kB), and the route once a second (about
  // 180 bytes a waypoint)
  if (f.mcap)
    bytes += rows * 5100.0 + static_cast<double>(scenario.route.waypoints.size()) * 180.0 *
                                 (config.control_period * rows + 1.0);
  return bytes;
}

std::string check_log_size(const Scenario& scenario, LogFormat format,
                           const std::filesystem::path& dir, std::size_t runs) {
  const double one = estimated_log_bytes(scenario, format);
  const double all = one * static_cast<double>(runs);
  const Config config = resolve(scenario);
  auto size = [](double bytes) {
    char b[32];
    if (bytes >= 1e9)
      std::snprintf(b, sizeof b, "%.3g GB", bytes / 1e9);
    else
      std::snprintf(b, sizeof b, "%.3g MB", bytes / 1e6);
    return std::string(b);
  };
  const std::string rows = std::to_string(config.steps + 1) + (runs == 1 ? " rows" : " rows each") +
                           ": simulation.duration x control_rate";
  std::error_code ec;
  std::filesystem::path probe = dir;
  while (!probe.empty() && !std::filesystem::exists(probe, ec)) probe = probe.parent_path();
  const auto space = std::filesystem::space(probe.empty() ? "." : probe, ec);
  const double free_bytes =
      ec ? std::numeric_limits<double>::infinity() : static_cast<double>(space.available);
  const std::string free_text =
      ec ? std::string("?") : std::to_string(space.available / 1000000) + " MB";
  // a log that cannot fit is refused; logs that would take half of the free space or more
  // than a GiB are warned of
  if (one > free_bytes)
    throw OutputError(scenario.name + ": the log would take about " + size(one) + " (" + rows +
                      "), more than the " + free_text + " free in " + dir.string() +
                      "; shorten simulation.duration, lower simulation.control_rate, or --no-log");
  if (all > 1024.0 * 1024.0 * 1024.0 || all > 0.5 * free_bytes)
    return scenario.name + ": " +
           (runs == 1 ? "the log will take about " + size(all) + " (" + rows + ")"
                      : "the logs of " + std::to_string(runs) + " runs will take about " +
                            size(all) + " (" + rows + ")") +
           " of the " + free_text + " free in " + dir.string() +
           "; --no-log skips it, or shorten simulation.duration";
  return "";
}

double estimate_wall_seconds(const Scenario& scenario, double probe_duration) {
  Scenario probe = scenario;
  probe.simulation.duration = std::min(scenario.simulation.duration, probe_duration);
  const auto t0 = std::chrono::steady_clock::now();
  (void)run_scenario(probe);
  const double wall = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  return wall * scenario.simulation.duration / probe.simulation.duration;
}

RunMetrics run_to_directory(const Scenario& scenario, const std::filesystem::path& dir,
                            bool write_log, LogFormat format,
                            const std::function<void(double t)>& progress) {
  const bool csv = write_log && format.csv;
  const bool mat = write_log && format.mat;
  const bool mcap = write_log && format.mcap;
  if (mat && !mat_export_available())
    throw OutputError(
        "--format mat: this slung was built without libmatio (install libmatio-dev and rebuild)");
  const Config config = resolve(scenario);
  // what a run writes, cleared first: no stale log or figures next to the new summary
  remove_owned(dir, {"log.csv", "log.mat", "log.mcap", "summary.json", "scenario.yaml",
                     "resolved.yaml", "figures"});
  std::optional<CsvLogWriter> log;
  if (csv) log.emplace(dir / "log.csv");
  std::optional<McapLogWriter> mcap_log;
  if (mcap) mcap_log.emplace(dir / "log.mcap", config);
  std::vector<StepRecord> records;
  if (mat) records.reserve(config.steps + 1);
  RunMetrics m;
  if (log || mat || mcap_log || progress) {
    m = run(config, [&](const StepRecord& r) {
      if (log) log->write(r);
      if (mcap_log) mcap_log->write(r);
      if (mat) records.push_back(r);
      if (progress && (r.k % 64 == 0 || r.k == config.steps)) progress(r.t);
    });
    if (mat) write_mat_log(dir / "log.mat", records);
    if (mcap_log) mcap_log->close();
    if (log) log->close();
  } else {
    m = run(config);
  }
  write_text(dir / "summary.json", summary_json(scenario, m));
  write_text(dir / "scenario.yaml", scenario_to_yaml(scenario));
  write_text(dir / "resolved.yaml", resolved_to_yaml(config));
  return m;
}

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
    if (!parse_feedback_controller(c))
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
    r.scenario.controller_type = *parse_controller_type(c);
    r.scenario.name = scenario.name + "/" + label;
    runs.push_back(std::move(r));
  };
  // without controllers: the scenario's own, in folders named by mode
  if (controllers.empty()) {
    for (const auto& m : modes) add(to_string(scenario.controller_type), m, m);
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
  write_text(dir / "compare.csv", csv);
  write_text(dir / "compare.json", j.dump(2) + "\n");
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
