#include "slung/campaign/campaign.hpp"

#include <unistd.h>

#ifdef SLUNG_HAVE_MPI
#include <mpi.h>
#endif

#include <algorithm>
#include <charconv>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <sstream>
#include <thread>

#include "slung/io/run_job.hpp"
#include "slung/io/scenario_yaml.hpp"

namespace slung::campaign {

namespace fs = std::filesystem;

void parse_shard(const std::string& text, std::size_t& shard, std::size_t& shards) {
  const auto bad = [&] {
    return io::ScenarioError("--shard " + text + ": expected i/K with 0 <= i < K");
  };
  const auto slash = text.find('/');
  if (slash == std::string::npos || text.find('/', slash + 1) != std::string::npos) throw bad();
  auto whole = [&](std::string_view part, std::size_t& out) {
    const auto r = std::from_chars(part.data(), part.data() + part.size(), out);
    return !part.empty() && r.ec == std::errc() && r.ptr == part.data() + part.size();
  };
  const std::string_view all(text);
  if (!whole(all.substr(0, slash), shard) || !whole(all.substr(slash + 1), shards) || shards == 0 ||
      shard >= shards)
    throw bad();
}

std::uint64_t stable_hash(const std::string& text) {
  std::uint64_t h = 14695981039346656037ull;
  for (unsigned char c : text) {
    h ^= c;
    h *= 1099511628211ull;
  }
  return h;
}

std::string plan_json(const SweepPlan& plan, const std::vector<std::string>& vary,
                      const std::vector<std::string>& grid) {
  nlohmann::ordered_json j;
  j["scenario"] = plan.scenario_file.string();
  j["runs"] = plan.runs;
  j["seed"] = plan.seed;
  j["total"] = plan.total();
  j["scenario_hash"] = stable_hash(plan.scenario_text);
  j["vary"] = vary;
  j["grid"] = grid;
  j["set"] = plan.sets;
  return j.dump(2) + "\n";
}

namespace {

// this process's place among MPI ranks (0 of 1 without mpirun)
void mpi_rank(int& rank, int& size) {
  rank = 0;
  size = 1;
#ifdef SLUNG_HAVE_MPI
  int on = 0;
  MPI_Initialized(&on);
  if (on) {
    MPI_Comm_rank(MPI_COMM_WORLD, &rank);
    MPI_Comm_size(MPI_COMM_WORLD, &size);
  }
#endif
}

void mpi_barrier(int size) {
#ifdef SLUNG_HAVE_MPI
  if (size > 1) MPI_Barrier(MPI_COMM_WORLD);
#else
  (void)size;
#endif
}

// every rank's rows on rank 0, which keeps them in its own part file
void mpi_gather(const std::vector<RunRow>& rows, int rank, int size, const fs::path& dir) {
#ifdef SLUNG_HAVE_MPI
  if (size <= 1) return;
  std::string mine;
  for (const auto& r : rows) mine += runs_csv_row(r);
  int n = static_cast<int>(mine.size());
  std::vector<int> sizes(static_cast<std::size_t>(size)), offsets(static_cast<std::size_t>(size));
  MPI_Gather(&n, 1, MPI_INT, sizes.data(), 1, MPI_INT, 0, MPI_COMM_WORLD);
  std::string all;
  if (rank == 0) {
    int total = 0;
    for (int r = 0; r < size; ++r) {
      offsets[static_cast<std::size_t>(r)] = total;
      total += sizes[static_cast<std::size_t>(r)];
    }
    all.resize(static_cast<std::size_t>(total));
  }
  MPI_Gatherv(mine.data(), n, MPI_CHAR, all.data(), sizes.data(), offsets.data(), MPI_CHAR, 0,
              MPI_COMM_WORLD);
  if (rank == 0) {
    const fs::path part = dir / "parts" / ("gathered-" + std::to_string(::getpid()) + ".csv");
    std::FILE* f = std::fopen(part.c_str(), "ab");
    if (f == nullptr) throw io::WriteError(part.string() + ": cannot create");
    try {
      io::append_durably(f, part, all);
    } catch (...) {
      std::fclose(f);
      throw;
    }
    std::fclose(f);
  }
#else
  (void)rows;
  (void)rank;
  (void)size;
  (void)dir;
#endif
}

}  // namespace

SweepPlan make_plan(const CampaignRequest& c) {
  SweepPlan plan;
  plan.scenario_file = c.scenario_file;
  plan.scenario_text = io::read_scenario_text(c.scenario_file);
  plan.sets = c.sets;
  plan.runs = c.runs;
  plan.seed = c.seed;
  for (const auto& v : c.vary) plan.vary.push_back(parse_vary(v));
  for (const auto& g : c.grid) plan.grid.push_back(parse_grid(g));
  if (plan.runs == 0) throw io::ScenarioError("--runs 0: at least one run");
  // the campaign's size, bounded before anything is allocated for it
  {
    long double total = static_cast<long double>(plan.runs);
    for (const auto& g : plan.grid) total *= static_cast<long double>(g.values.size());
    if (total > static_cast<long double>(kMaxRuns))
      throw io::ScenarioError("--runs " + std::to_string(plan.runs) + " with the grid: " +
                              "more than " + std::to_string(kMaxRuns) + " runs in all");
  }
  if (c.threads > kMaxThreads)
    throw io::ScenarioError("--threads " + std::to_string(c.threads) + ": at most " +
                            std::to_string(kMaxThreads));
  for (std::size_t i : c.only)
    if (i >= plan.total())
      throw io::ScenarioError("--only " + std::to_string(i) + ": the campaign has runs 0 to " +
                              std::to_string(plan.total() - 1));
  if (!c.best.empty()) {  // a metric it knows, before any run
    const bool maximize = c.best.size() > 4 && c.best.ends_with(":max");
    (void)best_runs({}, maximize ? c.best.substr(0, c.best.size() - 4) : c.best, maximize, 1);
    if (c.best_count == 0) throw io::ScenarioError("--best-count 0: at least 1");
  }
  // the base scenario itself must be valid
  (void)io::parse_scenario(plan.scenario_text, plan.sets, c.scenario_file,
                           fs::path(c.scenario_file).stem().string(),
                           fs::path(c.scenario_file).parent_path());
  return plan;
}

namespace {

// --best METRIC[:max] of a complete campaign: DIR/best.csv (runs.csv's rows, best first) and
// DIR/best.json (the ranking and what it ranked by)
void write_best(const SweepPlan& plan, const fs::path& dir, const CampaignRequest& c,
                CampaignResult& result) {
  const bool maximize = c.best.size() > 4 && c.best.ends_with(":max");
  const std::string metric = maximize ? c.best.substr(0, c.best.size() - 4) : c.best;
  result.best = best_runs(read_rows(dir / "runs.csv", plan), metric, maximize, c.best_count);
  for (const auto& g : plan.grid) result.best_columns.push_back(g.path);
  for (const auto& v : plan.vary) result.best_columns.push_back(v.path);
  std::string csv = runs_csv_header(plan);
  nlohmann::json j;
  j["metric"] = metric;
  j["maximize"] = maximize;
  j["count"] = c.best_count;
  j["runs"] = nlohmann::json::array();
  for (const RunRow& r : result.best) {
    csv += runs_csv_row(r);
    j["runs"].push_back(r.index);
  }
  io::write_file(dir / "best.csv", csv);
  io::write_file(dir / "best.json", j.dump(2) + "\n");
}

}  // namespace

CampaignResult run_campaign(const CampaignRequest& c) {
  int rank = 0, size = 1;
  mpi_rank(rank, size);
  CampaignResult result;
  result.root = rank == 0;

  // the campaign, validated before anything is written
  const SweepPlan plan = make_plan(c);
  SweepOptions o;
  o.threads = c.threads > 0 ? c.threads : std::max(1u, std::thread::hardware_concurrency());
  o.resume = c.resume;
  o.only = c.only;
  if (!c.shard.empty()) parse_shard(c.shard, o.shard, o.shards);
  if (size > 1) {
    o.shards *= static_cast<std::size_t>(size);
    o.shard = o.shard * static_cast<std::size_t>(size) + static_cast<std::size_t>(rank);
  }
  o.part_tag = (size > 1 ? "rank" + std::to_string(rank) + "-" : std::string()) +
               (c.shard.empty() ? std::string("local") : "shard" + std::to_string(o.shard)) + "-" +
               std::to_string(::getpid());

  const fs::path dir(c.out);
  const std::string this_plan = plan_json(plan, c.vary, c.grid);
  if (rank == 0) {
    io::prepare_output_directory(dir);
    std::error_code ec;
    if (fs::exists(dir / "sweep.json", ec)) {
      std::ifstream in(dir / "sweep.json");
      std::stringstream ss;
      ss << in.rdbuf();
      if (ss.str() != this_plan && o.only.empty())
        throw io::OutputError(
            c.out + ": holds a different campaign (sweep.json differs); use another --out");
      if (!c.resume && c.shard.empty() && o.only.empty() && fs::exists(dir / "parts", ec))
        throw io::OutputError(c.out +
                              ": holds runs of this campaign already; add --resume to continue it");
    }
    io::write_file(dir / "sweep.json", this_plan);
  }
  mpi_barrier(size);
  for (std::size_t i : o.only) {
    std::string line = "run " + std::to_string(i) + ":";
    for (const auto& s : run_overrides(plan, i)) line += " --set " + s;
    result.only_lines.push_back(line);
  }
  const std::vector<std::size_t> pending = pending_runs(plan, dir, o);
  mpi_barrier(size);  // everyone has read the done set
  if (rank == 0 && c.on_start) c.on_start(pending.size(), o.threads, plan);
  if (rank == 0) o.progress = c.progress;
  const auto rows = run_indices(plan, pending, dir, o);
  mpi_gather(rows, rank, size, dir);
  if (rank != 0) return result;
  result.ran = rows.size();
  for (const auto& r : rows)
    if (r.status != "completed") ++result.failed;
  result.total = plan.total();
  result.complete = merge_sweep(plan, dir, result.done);
  if (result.complete && !c.best.empty()) write_best(plan, dir, c, result);
  return result;
}

}  // namespace slung::campaign
