#pragma once
// `slung plot`: find the outputs under a folder (runs, compares, sweeps), write the data of
// the static figures next to them, and start the plotting script with an argument vector
// (no shell: any character in a path is passed as it is).

#include <filesystem>
#include <string>
#include <vector>

namespace slung::io {

struct PlotTarget {
  std::filesystem::path dir;       ///< run, compare or sweep folder
  std::filesystem::path scenario;  ///< scenario.yaml for the static figures (empty: sweep)
  std::filesystem::path out;       ///< where its figures go
};

/// The outputs in `dir` (itself, or its immediate sub-folders) with their figure folders
/// under `out`; throws OutputError when there are none or a run has no log.csv.
std::vector<PlotTarget> find_plot_targets(const std::filesystem::path& dir,
                                          const std::filesystem::path& out);

/// For each target with a scenario: create its figure folder and write figdata.json there.
void write_figure_data(const std::vector<PlotTarget>& targets);

/// Run `program args...` (found on PATH if it has no '/'), wait, and return its exit
/// status (128 + signal if killed; 127 if it could not start).
int run_program(const std::string& program, const std::vector<std::string>& args);

}  // namespace slung::io
