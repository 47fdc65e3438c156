#include "slung/io/run_job.hpp"

#include <cerrno>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <fstream>
#include <nlohmann/json.hpp>
#include <optional>

#include "slung/io/log_csv.hpp"
#include "slung/io/scenario_yaml.hpp"

namespace slung::io {
namespace {

void write_text(const std::filesystem::path& file, const std::string& text) {
  std::ofstream out(file, std::ios::binary);
  out << text;
  out.close();
  if (!out) throw OutputError(file.string() + ": cannot write (" + std::strerror(errno) + ")");
}

}  // namespace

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
}

RunMetrics run_to_directory(const Scenario& scenario, const std::filesystem::path& dir,
                            bool write_log, LogFormat format) {
  const bool csv = write_log && format != LogFormat::kMat;
  const bool mat = write_log && format != LogFormat::kCsv;
  if (mat && !mat_export_available())
    throw OutputError(
        "--format mat: this slung was built without libmatio (install libmatio-dev and rebuild)");
  std::optional<CsvLogWriter> log;
  try {
    if (csv) log.emplace(dir / "log.csv");
  } catch (const std::exception& e) {
    throw OutputError(e.what());
  }
  std::vector<StepRecord> records;
  if (mat)
    records.reserve(
        static_cast<std::size_t>(scenario.simulation.duration * scenario.simulation.control_rate) +
        2);
  RunMetrics m;
  if (log || mat) {
    m = run_scenario(scenario, [&](const StepRecord& r) {
      if (log) log->write(r);
      if (mat) records.push_back(r);
    });
    if (mat) write_mat_log(dir / "log.mat", records);
    if (log) try {
        log->close();
      } catch (const std::exception& e) {
        throw OutputError(e.what());
      }
  } else {
    m = run_scenario(scenario);
  }
  write_text(dir / "summary.json", summary_json(scenario, m));
  write_text(dir / "scenario.yaml", scenario_to_yaml(scenario));
  return m;
}

namespace {

const char* const kCompareKeys[] = {
    "swing_peak_deg",       "swing_residual_rms_deg", "swing_residual_max_deg",
    "swing_settle_time_s",  "tracking_error_mean_m",  "tracking_error_max_m",
    "tracking_error_rms_m", "final_position_error_m", "reference_speed_peak_mps",
    "arrival_lag_s",        "wind_estimate_error_N",  "swing_rms_deg"};

double metric(const RunMetrics& m, const std::string& key) {
  if (key == "swing_peak_deg") return m.swing_peak_deg;
  if (key == "swing_residual_rms_deg") return m.swing_residual_rms_deg;
  if (key == "swing_residual_max_deg") return m.swing_residual_max_deg;
  if (key == "swing_settle_time_s") return m.swing_settle_time_s;
  if (key == "tracking_error_mean_m") return m.tracking_error_mean_m;
  if (key == "tracking_error_max_m") return m.tracking_error_max_m;
  if (key == "tracking_error_rms_m") return m.tracking_error_rms_m;
  if (key == "final_position_error_m") return m.final_position_error_m;
  if (key == "reference_speed_peak_mps") return m.reference_speed_peak_mps;
  if (key == "arrival_lag_s") return m.arrival_lag_s;
  if (key == "wind_estimate_error_N") return m.wind_estimate_error_N;
  return m.swing_rms_deg;
}

}  // namespace

std::vector<std::pair<std::string, RunMetrics>> run_compare(const Scenario& scenario,
                                                            const std::vector<std::string>& modes,
                                                            const std::filesystem::path& dir,
                                                            bool write_log) {
  std::vector<std::pair<std::string, RunMetrics>> rows;
  for (const auto& name : modes) {
    Scenario s = scenario;
    s.damping.mode = *parse_damping_mode(name);
    s.name = scenario.name + "/" + name;
    const std::filesystem::path sub = dir / name;
    prepare_output_directory(sub);
    rows.emplace_back(name, run_to_directory(s, sub, write_log));
  }
  // compare.csv and compare.json: one row per mode
  std::string csv = "mode";
  for (const char* k : kCompareKeys) csv += std::string(",") + k;
  csv += "\n";
  nlohmann::json j;
  j["scenario"] = scenario.name;
  j["slung_version"] = SLUNG_VERSION;
  for (const auto& [name, m] : rows) {
    csv += name;
    nlohmann::json row;
    row["mode"] = name;
    for (const char* k : kCompareKeys) {
      const double v = metric(m, k);
      char buf[32];
      std::snprintf(buf, sizeof buf, "%.9g", v);
      csv += std::string(",") + (std::isfinite(v) ? buf : "");
      row[k] = std::isfinite(v) ? nlohmann::json(v) : nlohmann::json();
    }
    csv += "\n";
    j["modes"].push_back(row);
  }
  write_text(dir / "compare.csv", csv);
  write_text(dir / "compare.json", j.dump(2) + "\n");
  return rows;
}

std::string compare_table(const std::vector<std::pair<std::string, RunMetrics>>& rows) {
  const RunMetrics* none = nullptr;
  for (const auto& [name, m] : rows)
    if (name == "none") none = &m;
  std::string out;
  char line[512];
  std::snprintf(line, sizeof line, "%-16s %9s %9s %9s %9s %10s %10s %9s %9s %12s\n", "mode",
                "swing_pk", "resid_rms", "resid_max", "settle_s", "err_mean_m", "err_max_m",
                "v_ref_pk", "lag_s", "resid/none_%");
  out += line;
  auto num = [](double v, const char* fmt) {
    char b[32];
    if (!std::isfinite(v)) return std::string("-");
    std::snprintf(b, sizeof b, fmt, v);
    return std::string(b);
  };
  for (const auto& [name, m] : rows) {
    const double ratio = none != nullptr
                             ? 100.0 * m.swing_residual_rms_deg / none->swing_residual_rms_deg
                             : std::numeric_limits<double>::quiet_NaN();
    std::snprintf(
        line, sizeof line, "%-16s %9s %9s %9s %9s %10s %10s %9s %9s %12s\n", name.c_str(),
        num(m.swing_peak_deg, "%.2f").c_str(), num(m.swing_residual_rms_deg, "%.3f").c_str(),
        num(m.swing_residual_max_deg, "%.3f").c_str(), num(m.swing_settle_time_s, "%.1f").c_str(),
        num(m.tracking_error_mean_m, "%.4f").c_str(), num(m.tracking_error_max_m, "%.4f").c_str(),
        num(m.reference_speed_peak_mps, "%.3f").c_str(), num(m.arrival_lag_s, "%.2f").c_str(),
        num(ratio, "%.2f").c_str());
    out += line;
  }
  return out;
}

std::string metrics_table(const std::vector<std::pair<std::string, RunMetrics>>& rows) {
  std::string out;
  char line[512];
  std::snprintf(line, sizeof line, "%-22s %10s %10s %10s %10s %10s %10s %10s %9s %9s\n", "scenario",
                "err_mean_m", "err_max_m", "err_rms_m", "final_m", "swing_pk", "swing_rms",
                "w_err_N", "wall_s", "x_realtime");
  out += line;
  for (const auto& [name, m] : rows) {
    std::snprintf(line, sizeof line,
                  "%-22s %10.4f %10.4f %10.4f %10.4f %10.2f %10.2f %10.4f %9.4f %9.0f\n",
                  name.c_str(), m.tracking_error_mean_m, m.tracking_error_max_m,
                  m.tracking_error_rms_m, m.final_position_error_m, m.swing_peak_deg,
                  m.swing_rms_deg, m.wind_estimate_error_N, m.wall_time_s, m.realtime_factor);
    out += line;
  }
  return out;
}

}  // namespace slung::io
