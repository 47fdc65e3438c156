#pragma once
// Monte Carlo and grid campaigns (`slung sweep`): run i's overrides derive only from the
// campaign seed S and i, so any run can be repeated alone; runs execute on threads, MPI
// ranks or shards, append their rows to part files as they finish (so an interrupted
// campaign resumes without losing or repeating a run), and merge into runs.csv and
// aggregate.json, identical for any split.

#include <atomic>
#include <cstdint>
#include <filesystem>
#include <functional>
#include <string>
#include <vector>

#include "slung/analysis/metrics.hpp"

namespace slung::campaign {

/// --vary PATH=DIST(ARGS): uniform(a,b), normal(mu,sigma), loguniform(a,b), choice(v1,...).
/// a, b may be vectors ([..]) for vector fields (component-wise).
struct VarySpec {
  enum class Kind { kUniform, kNormal, kLogUniform, kChoice } kind = Kind::kUniform;
  std::string path;
  std::vector<std::vector<double>> args;  ///< numeric arguments (each a scalar or a vector)
  std::vector<std::string> choices;       ///< YAML texts of choice(...)
};
/// Parse and check a --vary spec; throws ScenarioError (one line) if it is bad.
VarySpec parse_vary(const std::string& text);

/// --grid PATH=[v1,v2,...]: every value, crossed with the other grids.
struct GridSpec {
  std::string path;
  std::vector<std::string> values;  ///< YAML texts
};
GridSpec parse_grid(const std::string& text);

struct SweepPlan {
  std::string scenario_text;  ///< the base scenario file's content
  std::filesystem::path scenario_file;
  std::vector<std::string> sets;  ///< --set overrides for every run
  std::vector<VarySpec> vary;
  std::vector<GridSpec> grid;
  std::size_t runs = 1;  ///< random draws per grid point
  std::uint64_t seed = 1;
  std::size_t total() const;  ///< runs x product of the grid sizes
};

/// The overrides of run i (grid values, sampled values, derived noise seeds), as --set texts.
std::vector<std::string> run_overrides(const SweepPlan& plan, std::size_t index);

/// One finished run.
struct RunRow {
  std::size_t index = 0;
  std::string status;      ///< completed, diverged, faulted, unstable (RunStatus), or invalid
  std::string reason;      ///< why, when not completed
  std::string mode;        ///< damping mode
  std::string controller;  ///< controller.type
  std::vector<std::string> values;  ///< the varied and gridded values, in plan order
  double load_length = 0.0, tuning_length = 0.0;
  RunMetrics metrics;
};

/// Run i to the end (or to divergence). Never throws: failures are rows.
/// `cancel`, if given, stops the run at the next step once it reads true (status stopped).
RunRow execute_run(const SweepPlan& plan, std::size_t index,
                   const std::atomic<bool>* cancel = nullptr);

/// runs.csv: header and a row.
std::string runs_csv_header(const SweepPlan& plan);
std::string runs_csv_row(const RunRow& row);
/// Parse the rows of runs/part files (malformed or partial lines are skipped).
std::vector<RunRow> read_rows(const std::filesystem::path& file, const SweepPlan& plan);
/// aggregate.json: mean, std, p5, p50, p95, min, max of each metric, over all runs, per
/// damping mode, per controller and per controller and mode, with counts of ok and failed
/// runs.
std::string aggregate_json(const SweepPlan& plan, const std::vector<RunRow>& rows);

struct SweepOptions {
  std::size_t threads = 1;
  std::size_t shard = 0, shards = 1;  ///< this process runs indices with i % shards == shard
  bool resume = false;
  std::string part_tag = "local";  ///< name of this process's part file
  std::vector<std::size_t> only;   ///< if set, exactly these indices
  /// called after each finished row (with the rows done by this call so far), under the
  /// lock that orders the part file; keep it short
  std::function<void(std::size_t done)> progress;
};

/// Indices still to run: all of this shard's minus those in DIR/parts/*.csv (with resume).
std::vector<std::size_t> pending_runs(const SweepPlan& plan, const std::filesystem::path& dir,
                                      const SweepOptions& options);

/// Run `indices` on options.threads threads, appending each row to DIR/parts/<tag>.csv as it
/// finishes. Returns the rows of this call.
std::vector<RunRow> run_indices(const SweepPlan& plan, const std::vector<std::size_t>& indices,
                                const std::filesystem::path& dir, const SweepOptions& options);

/// Merge DIR/parts/*.csv. When every index is present, write DIR/runs.csv (sorted by index)
/// and DIR/aggregate.json and return true; else return false (shards still to come).
bool merge_sweep(const SweepPlan& plan, const std::filesystem::path& dir, std::size_t& done);

/// The n completed runs with the least metric (the greatest with maximize), best first; runs
/// without a value are left out. Throws io::ScenarioError when metric is not a campaign
/// metric (the message lists them).
std::vector<RunRow> best_runs(std::vector<RunRow> rows, const std::string& metric, bool maximize,
                              std::size_t n);

/// Wall time [s] one run of the plan takes on one thread, from a probe: the base scenario
/// (with the plan's --set) run for min(duration, probe_duration) simulated seconds, scaled.
double estimate_run_seconds(const SweepPlan& plan, double probe_duration = 2.0);

}  // namespace slung::campaign
