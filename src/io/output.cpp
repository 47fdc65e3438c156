#include "slung/io/output.hpp"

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

}  // namespace slung::io
