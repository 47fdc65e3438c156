#pragma once
// A whole `slung sweep` campaign: validate the request, write DIR/sweep.json (the campaign's
// identity), run this process's share on threads (and, under mpirun, split over MPI ranks
// with rank 0 gathering), merge the part files. What the CLI prints comes back as data.

#include <cstdint>
#include <functional>
#include <string>
#include <vector>

#include "slung/campaign/sweep.hpp"

namespace slung::campaign {

/// Bounds of a campaign: runs in all (grid points x draws), and worker threads.
constexpr unsigned long long kMaxRuns = 10000000;
constexpr unsigned long long kMaxThreads = 1024;

struct CampaignRequest {
  std::string scenario_file, out;
  std::string shard;                  ///< "i/K" or empty
  std::size_t runs = 1, threads = 0;  ///< threads 0 = all cores
  std::uint64_t seed = 1;
  std::vector<std::string> vary, grid, sets;
  std::vector<std::size_t> only;
  bool resume = false;
  /// --best METRIC[:max]: when the campaign is complete, rank its completed runs by this
  /// metric (least first; greatest with :max), print the best and write DIR/best.csv and
  /// DIR/best.json
  std::string best;
  std::size_t best_count = 10;
  /// called on rank 0 once the runs to do are known, before any runs: how many, on how
  /// many threads here, and the plan (for a time estimate)
  std::function<void(std::size_t pending, std::size_t threads, const SweepPlan& plan)> on_start;
  /// called after each run finished here, with the runs finished so far
  std::function<void(std::size_t done)> progress;
};

struct CampaignResult {
  bool root = true;                       ///< false on MPI ranks other than 0 (print nothing)
  std::vector<std::string> only_lines;    ///< "run i: --set ..." for --only
  std::size_t ran = 0, failed = 0;        ///< runs of this call, and those not completed
  std::size_t done = 0, total = 0;        ///< rows merged so far, of the campaign's total
  bool complete = false;                  ///< runs.csv and aggregate.json written
  std::vector<RunRow> best;               ///< with --best on a complete campaign, best first
  std::vector<std::string> best_columns;  ///< the varied paths, for printing the best
};

/// --shard i/K with 0 <= i < K; throws io::ScenarioError naming the argument.
void parse_shard(const std::string& text, std::size_t& shard, std::size_t& shards);

/// FNV-1a (64 bit) of a text: the same on every platform and standard library.
std::uint64_t stable_hash(const std::string& text);

/// DIR/sweep.json: scenario, runs, seed, total, the scenario's stable hash, vary, grid, set.
std::string plan_json(const SweepPlan& plan, const std::vector<std::string>& vary,
                      const std::vector<std::string>& grid);

/// The campaign's plan (the scenario file read, every --vary / --grid parsed, the size and
/// thread count bounded, the base scenario checked); throws io::ScenarioError naming the
/// argument. run_campaign() and the Python bindings start here.
SweepPlan make_plan(const CampaignRequest& request);

/// Run the campaign; throws io::ScenarioError (bad request) or io::OutputError (DIR).
CampaignResult run_campaign(const CampaignRequest& request);

}  // namespace slung::campaign
