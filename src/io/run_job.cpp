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

#include "slung/analysis/run_loop.hpp"
#include "slung/io/log_csv.hpp"
#include "slung/io/log_mcap.hpp"
#include "slung/io/scenario_yaml.hpp"

namespace slung::io {
namespace {

void write_text(const std::filesystem::path& file, const std::string& text) {
  write_file(file, text);
}

}  // namespace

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

}  // namespace slung::io
