#include "slung/io/run_job.hpp"

#include <cerrno>
#include <cstdio>
#include <cstring>
#include <fstream>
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
                            bool write_log) {
  std::optional<CsvLogWriter> log;
  try {
    if (write_log) log.emplace(dir / "log.csv");
  } catch (const std::exception& e) {
    throw OutputError(e.what());
  }
  RunMetrics m;
  if (log) {
    m = run_scenario(scenario, [&](const StepRecord& r) { log->write(r); });
    try {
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
