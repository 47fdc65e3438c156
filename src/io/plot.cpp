#include "slung/io/plot.hpp"

#include <spawn.h>
#include <sys/wait.h>

#include <algorithm>
#include <cerrno>
#include <fstream>
#include <nlohmann/json.hpp>

#include "slung/io/run_job.hpp"
#include "slung/io/scenario_yaml.hpp"

extern char** environ;

namespace slung::io {

namespace fs = std::filesystem;

namespace {

bool is_run(const fs::path& d) {
  return fs::is_regular_file(d / "summary.json") && fs::is_regular_file(d / "scenario.yaml");
}
bool is_compare(const fs::path& d) { return fs::is_regular_file(d / "compare.json"); }
bool is_sweep(const fs::path& d) {
  return fs::is_regular_file(d / "runs.csv") && fs::is_regular_file(d / "aggregate.json");
}
bool is_analysis(const fs::path& d) { return fs::is_regular_file(d / "analysis.json"); }
bool is_estimate(const fs::path& d) {
  return fs::is_regular_file(d / "estimate.json") && fs::is_regular_file(d / "estimate.csv");
}
bool is_output(const fs::path& d) {
  return is_run(d) || is_compare(d) || is_sweep(d) || is_analysis(d) || is_estimate(d);
}

}  // namespace

std::vector<PlotTarget> find_plot_targets(const fs::path& dir, const fs::path& out) {
  std::error_code ec;
  if (!fs::is_directory(dir, ec))
    throw OutputError(dir.string() +
                      ": not a directory (give the --out folder of slung run or compare)");
  std::vector<fs::path> found;
  if (is_output(dir)) {
    found.push_back(dir);
  } else {
    for (const auto& e : fs::directory_iterator(dir, ec))
      if (e.is_directory() && is_output(e.path())) found.push_back(e.path());
    std::sort(found.begin(), found.end());
  }
  if (found.empty())
    throw OutputError(dir.string() +
                      ": no slung output found (expected summary.json + scenario.yaml of `slung "
                      "run`, compare.json of `slung compare`, analysis.json of `slung analyze`, "
                      "estimate.json of `slung estimate`, or folders holding them)");
  std::vector<PlotTarget> targets;
  for (const auto& d : found) {
    PlotTarget t{d, d / "scenario.yaml", out / fs::relative(d, dir) / "figures"};
    if (is_sweep(d) || is_analysis(d) || is_estimate(d)) {  // their figures need no run logs
      t.scenario.clear();
      targets.push_back(t);
      continue;
    }
    std::vector<fs::path> runs;
    if (is_compare(d)) {
      // the runs compare.json names (DIR/<label>/: a mode, a controller or controller/mode)
      std::ifstream in(d / "compare.json");
      const nlohmann::json j = nlohmann::json::parse(in, nullptr, false);
      // rows under "runs", each with its folder in "label"; compare.json of slung before
      // --controllers has them under "modes", the folder in "mode"
      const bool old = j.is_object() && !j.contains("runs") && j.contains("modes");
      const char* rows = old ? "modes" : "runs";
      const char* key = old ? "mode" : "label";
      if (j.is_object() && j.contains(rows) && j[rows].is_array())
        for (const auto& row : j[rows])
          if (row.is_object() && row.contains(key) && row[key].is_string()) {
            const std::string label = row[key].get<std::string>();
            const fs::path r = d / label;
            // a label is a folder below DIR (never .. or absolute)
            if (label.find("..") == std::string::npos && !fs::path(label).is_absolute() &&
                is_run(r))
              runs.push_back(r);
          }
      if (runs.empty()) throw OutputError(d.string() + ": compare.json without the per-mode runs");
      t.scenario = runs.front() / "scenario.yaml";
    } else {
      runs.push_back(d);
    }
    for (const auto& r : runs)
      if (!fs::is_regular_file(r / "log.csv"))
        throw OutputError(r.string() +
                          ": no log.csv to plot (it was run with --no-log or --format mat)");
    targets.push_back(t);
  }
  return targets;
}

void write_figure_data(const std::vector<PlotTarget>& targets) {
  for (const auto& t : targets) {
    prepare_output_directory(t.out);
    if (t.scenario.empty()) continue;
    write_file(t.out / "figdata.json", figure_data_json(load_scenario(t.scenario)));
  }
}

int run_program(const std::string& program, const std::vector<std::string>& args) {
  std::vector<std::string> words{program};
  words.insert(words.end(), args.begin(), args.end());
  std::vector<char*> argv;
  for (auto& w : words) argv.push_back(w.data());
  argv.push_back(nullptr);
  pid_t pid = 0;
  const int rc = program.find('/') == std::string::npos
                     ? posix_spawnp(&pid, program.c_str(), nullptr, nullptr, argv.data(), environ)
                     : posix_spawn(&pid, program.c_str(), nullptr, nullptr, argv.data(), environ);
  if (rc != 0) return 127;
  int status = 0;
  while (waitpid(pid, &status, 0) < 0)
    if (errno != EINTR) return 127;
  if (WIFEXITED(status)) return WEXITSTATUS(status);
  if (WIFSIGNALED(status)) return 128 + WTERMSIG(status);
  return 1;
}

}  // namespace slung::io
