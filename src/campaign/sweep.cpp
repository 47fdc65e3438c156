#include "slung/campaign/sweep.hpp"

#include <yaml-cpp/yaml.h>

#include <algorithm>
#include <atomic>
#include <cerrno>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <exception>
#include <fstream>
#include <map>
#include <mutex>
#include <nlohmann/json.hpp>
#include <sstream>
#include <thread>

#include "slung/analysis/run_loop.hpp"
#include "slung/io/atomic_file.hpp"
#include "slung/io/run_job.hpp"
#include "slung/io/scenario_yaml.hpp"

namespace slung::campaign {
namespace {

[[noreturn]] void bad(const std::string& msg) { throw io::ScenarioError(msg); }

bool known_field(const std::string& path) {
  for (const auto& f : io::scenario_fields())
    if (f.path == path) return true;
  return false;
}

std::string number(double v) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.17g", v);
  return buf;
}

std::uint64_t mix(std::uint64_t a, std::uint64_t b) {
  std::uint64_t z = a * 0x9E3779B97F4A7C15ull + b + 0x632BE59BD9B4E019ull;
  z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ull;
  z = (z ^ (z >> 27)) * 0x94D049BB133111EBull;
  return z ^ (z >> 31);
}

// the metrics of a row, in column order: the campaign metrics of metric_table()
const std::vector<const MetricInfo*>& metrics() {
  static const std::vector<const MetricInfo*> list = [] {
    std::vector<const MetricInfo*> out;
    for (const MetricInfo& m : metric_table())
      if (m.campaign) out.push_back(&m);
    return out;
  }();
  return list;
}

std::string quoted(const std::string& s) {
  std::string out = "\"";
  for (char c : s) out += c == '"' ? std::string("''") : std::string(1, c == '\n' ? ' ' : c);
  return out + "\"";
}

std::vector<std::string> split_csv(const std::string& line) {
  std::vector<std::string> cells;
  std::string cell;
  bool in_quotes = false;
  for (char c : line) {
    if (c == '"') {
      in_quotes = !in_quotes;
    } else if (c == ',' && !in_quotes) {
      cells.push_back(cell);
      cell.clear();
    } else {
      cell += c;
    }
  }
  cells.push_back(cell);
  return cells;
}

std::vector<double> numbers_of(const YAML::Node& n, const std::string& spec) {
  std::vector<double> v;
  try {
    if (n.IsSequence())
      for (const auto& e : n) v.push_back(e.as<double>());
    else
      v.push_back(n.as<double>());
  } catch (const YAML::Exception&) {
    bad("--vary " + spec + ": arguments must be numbers or [vectors]");
  }
  for (double x : v)
    if (!std::isfinite(x)) bad("--vary " + spec + ": arguments must be finite");
  return v;
}

}  // namespace

VarySpec parse_vary(const std::string& text) {
  VarySpec v;
  const auto eq = text.find('=');
  if (eq == std::string::npos || eq == 0)
    bad("--vary " + text + ": expected PATH=DIST(ARGS), e.g. load.length=uniform(3.4,5.0)");
  v.path = text.substr(0, eq);
  if (!known_field(v.path))
    bad("--vary " + text + ": unknown field '" + v.path + "' (see slung fields)");
  const std::string dist = text.substr(eq + 1);
  const auto open = dist.find('(');
  if (open == std::string::npos || dist.back() != ')')
    bad("--vary " + text +
        ": expected uniform(a,b), normal(mu,sigma), loguniform(a,b) or choice(v1,v2,...)");
  const std::string name = dist.substr(0, open);
  const std::string inner = dist.substr(open + 1, dist.size() - open - 2);
  YAML::Node args;
  try {
    args = YAML::Load("[" + inner + "]");
  } catch (const YAML::Exception&) {
    bad("--vary " + text + ": cannot read the arguments '" + inner + "'");
  }
  if (name == "choice") {
    v.kind = VarySpec::Kind::kChoice;
    if (args.size() == 0) bad("--vary " + text + ": choice() needs at least one value");
    for (const auto& a : args) {
      YAML::Emitter e;
      e << YAML::Flow << a;
      v.choices.push_back(e.c_str());
    }
    return v;
  }
  if (name == "uniform")
    v.kind = VarySpec::Kind::kUniform;
  else if (name == "normal")
    v.kind = VarySpec::Kind::kNormal;
  else if (name == "loguniform")
    v.kind = VarySpec::Kind::kLogUniform;
  else
    bad("--vary " + text + ": unknown distribution '" + name +
        "' (uniform, normal, loguniform, choice)");
  if (args.size() != 2) bad("--vary " + text + ": " + name + "() takes 2 arguments");
  v.args = {numbers_of(args[0], text), numbers_of(args[1], text)};
  if (v.args[0].size() != v.args[1].size())
    bad("--vary " + text + ": the two arguments differ in length");
  for (std::size_t i = 0; i < v.args[0].size(); ++i) {
    const double a = v.args[0][i], b = v.args[1][i];
    if (v.kind == VarySpec::Kind::kNormal && b < 0.0)
      bad("--vary " + text + ": sigma = " + number(b) + " must be >= 0");
    if (v.kind != VarySpec::Kind::kNormal && a > b)
      bad("--vary " + text + ": min = " + number(a) + " is greater than max = " + number(b));
    if (v.kind == VarySpec::Kind::kLogUniform && !(a > 0.0))
      bad("--vary " + text + ": loguniform needs min > 0, got " + number(a));
  }
  return v;
}

GridSpec parse_grid(const std::string& text) {
  GridSpec g;
  const auto eq = text.find('=');
  if (eq == std::string::npos || eq == 0) bad("--grid " + text + ": expected PATH=[v1,v2,...]");
  g.path = text.substr(0, eq);
  if (!known_field(g.path))
    bad("--grid " + text + ": unknown field '" + g.path + "' (see slung fields)");
  YAML::Node n;
  try {
    n = YAML::Load(text.substr(eq + 1));
  } catch (const YAML::Exception&) {
    bad("--grid " + text + ": the values are not a YAML list");
  }
  if (!n.IsSequence() || n.size() == 0)
    bad("--grid " + text + ": expected a non-empty list [v1,v2,...]");
  for (const auto& a : n) {
    YAML::Emitter e;
    e << YAML::Flow << a;
    g.values.push_back(e.c_str());
  }
  return g;
}

std::size_t SweepPlan::total() const {
  std::size_t n = runs;
  for (const auto& g : grid) n *= g.values.size();
  return n;
}

std::vector<std::string> run_overrides(const SweepPlan& plan, std::size_t index) {
  std::vector<std::string> out;
  // grid point: mixed radix of index / runs
  std::size_t point = index / plan.runs;
  for (auto it = plan.grid.rbegin(); it != plan.grid.rend(); ++it) {
    out.insert(out.begin(), it->path + "=" + it->values[point % it->values.size()]);
    point /= it->values.size();
  }
  // random draws: only from (seed, index)
  NormalRandom rng(mix(plan.seed, index));
  for (const auto& v : plan.vary) {
    if (v.kind == VarySpec::Kind::kChoice) {
      const auto k =
          static_cast<std::size_t>(rng.uniform() * static_cast<double>(v.choices.size()));
      out.push_back(v.path + "=" + v.choices[std::min(k, v.choices.size() - 1)]);
      continue;
    }
    std::vector<double> x;
    for (std::size_t i = 0; i < v.args[0].size(); ++i) {
      const double a = v.args[0][i], b = v.args[1][i];
      switch (v.kind) {
        case VarySpec::Kind::kUniform:
          x.push_back(a + (b - a) * rng.uniform());
          break;
        case VarySpec::Kind::kNormal:
          x.push_back(a + b * rng.normal());
          break;
        default:
          x.push_back(std::exp(std::log(a) + (std::log(b) - std::log(a)) * rng.uniform()));
          break;
      }
    }
    std::string text;
    if (x.size() == 1) {
      text = number(x[0]);
    } else {
      text = "[";
      for (std::size_t i = 0; i < x.size(); ++i) text += (i ? "," : "") + number(x[i]);
      text += "]";
    }
    out.push_back(v.path + "=" + text);
  }
  // the noise of this run, unless the campaign sets it
  auto varied = [&](const std::string& path) {
    for (const auto& v : plan.vary)
      if (v.path == path) return true;
    for (const auto& g : plan.grid)
      if (g.path == path) return true;
    return false;
  };
  if (!varied("sensors.seed"))
    out.push_back("sensors.seed=" + std::to_string(mix(plan.seed, index) % 1000000007ull));
  if (!varied("wind.turbulence.seed"))
    out.push_back("wind.turbulence.seed=" +
                  std::to_string(mix(plan.seed ^ 0x5eedull, index) % 1000000007ull));
  return out;
}

RunRow execute_run(const SweepPlan& plan, std::size_t index, const std::atomic<bool>* cancel) {
  RunRow row;
  row.index = index;
  const std::vector<std::string> own = run_overrides(plan, index);
  for (std::size_t i = 0; i < plan.grid.size() + plan.vary.size(); ++i) {
    const std::string& o = own[i];
    row.values.push_back(o.substr(o.find('=') + 1));
  }
  try {
    std::vector<std::string> sets = plan.sets;
    sets.insert(sets.end(), own.begin(), own.end());
    const Scenario s =
        io::parse_scenario(plan.scenario_text, sets, plan.scenario_file.string(),
                           plan.scenario_file.stem().string(), plan.scenario_file.parent_path());
    row.mode = to_string(s.damping.mode);
    row.controller = s.controller_type;
    const Config config = resolve(s);
    row.load_length = s.system.load.length;
    row.tuning_length = config.controller.damping.tuning_length;
    row.metrics = cancel == nullptr ? run(config) : run(config, [cancel](const StepRecord&) {
      return !cancel->load(std::memory_order_relaxed);
    });
    row.status = to_string(row.metrics.status);
    if (row.metrics.status == RunStatus::kDiverged || row.metrics.status == RunStatus::kUnstable)
      row.reason = std::string(row.metrics.status_reason) +
                   " at t = " + number(row.metrics.status_time_s) + " s";
    else if (row.metrics.status == RunStatus::kSwingExceeded)
      row.reason = std::string(row.metrics.status_reason) + " (peak " +
                   number(row.metrics.swing_peak_deg) + " deg)";
    else if (row.metrics.status == RunStatus::kSaturated)
      row.reason = std::string(row.metrics.status_reason) + " (" +
                   number(row.metrics.saturation_time_s) + " s)";
    else if (row.metrics.status == RunStatus::kFaulted)
      row.reason =
          std::to_string(row.metrics.controller_faults) + " control steps with a fault status";
  } catch (const std::exception& e) {
    row.status = "invalid";
    row.reason = e.what();
  }
  return row;
}

std::string runs_csv_header(const SweepPlan& plan) {
  std::string h = "index,status,reason,damping_mode,controller";
  for (const auto& g : plan.grid) h += "," + g.path;
  for (const auto& v : plan.vary) h += "," + v.path;
  h += ",load_length_m,tuning_length_m";
  for (const MetricInfo* m : metrics()) h += std::string(",") + m->name;
  return h + "\n";
}

std::string runs_csv_row(const RunRow& r) {
  std::string s = std::to_string(r.index) + "," + r.status + "," + quoted(r.reason) + "," + r.mode +
                  "," + r.controller;
  for (const auto& v : r.values) s += "," + quoted(v);
  s += "," + number(r.load_length) + "," + number(r.tuning_length);
  for (const MetricInfo* m : metrics()) {
    const double v = m->get(r.metrics);
    s += "," + (std::isfinite(v) ? number(v) : std::string(""));
  }
  return s + "\n";
}

std::vector<RunRow> read_rows(const std::filesystem::path& file, const SweepPlan& plan) {
  std::vector<RunRow> rows;
  std::ifstream in(file, std::ios::binary);
  std::string text((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  const std::size_t columns = 7 + plan.grid.size() + plan.vary.size() + metrics().size();
  std::size_t start = 0;
  while (start < text.size()) {
    const auto end = text.find('\n', start);
    if (end == std::string::npos) break;  // a partial last line (killed mid-write)
    const std::string line = text.substr(start, end - start);
    start = end + 1;
    if (line.rfind("index,", 0) == 0) continue;
    const auto c = split_csv(line);
    if (c.size() != columns) continue;
    RunRow r;
    try {
      r.index = std::stoull(c[0]);
    } catch (...) {
      continue;
    }
    r.status = c[1];
    r.reason = c[2];
    r.mode = c[3];
    r.controller = c[4];
    std::size_t j = 5;
    for (std::size_t i = 0; i < plan.grid.size() + plan.vary.size(); ++i)
      r.values.push_back(c[j++]);
    r.load_length = std::strtod(c[j++].c_str(), nullptr);
    r.tuning_length = std::strtod(c[j++].c_str(), nullptr);
    for (const MetricInfo* m : metrics()) {
      const double v = c[j].empty() ? std::nan("") : std::strtod(c[j].c_str(), nullptr);
      m->set(r.metrics, v);
      ++j;
    }
    rows.push_back(std::move(r));
  }
  return rows;
}

std::string aggregate_json(const SweepPlan& plan, const std::vector<RunRow>& rows) {
  nlohmann::json j;
  j["slung_version"] = SLUNG_VERSION;
  j["scenario"] = plan.scenario_file.string();
  j["runs"] = plan.total();
  j["seed"] = plan.seed;
  for (const MetricInfo* m : metrics())
    j["metric_info"][m->name] = {{"unit", m->unit}, {"description", m->description}};
  std::map<std::string, std::vector<const RunRow*>> groups;
  for (const auto& r : rows) {
    groups["all"].push_back(&r);
    groups["mode=" + r.mode].push_back(&r);
    if (!r.controller.empty()) {
      groups["controller=" + r.controller].push_back(&r);
      groups["controller=" + r.controller + ",mode=" + r.mode].push_back(&r);
    }
  }
  for (const auto& [name, members] : groups) {
    nlohmann::json g;
    std::map<std::string, std::size_t> status;
    for (const RunRow* r : members) ++status[r->status];
    g["count"] = members.size();
    g["status"] = status;
    for (const MetricInfo* m : metrics()) {
      std::vector<double> v;
      for (const RunRow* r : members) {
        const double x = m->get(r->metrics);
        if (r->status == "completed" && std::isfinite(x)) v.push_back(x);
      }
      nlohmann::json s;
      s["n"] = v.size();
      if (!v.empty()) {
        std::sort(v.begin(), v.end());
        double mean = 0.0;
        for (double x : v) mean += x;
        mean /= static_cast<double>(v.size());
        double var = 0.0;
        for (double x : v) var += (x - mean) * (x - mean);
        auto pct = [&](double q) {
          const double pos = q * static_cast<double>(v.size() - 1);
          const auto lo = static_cast<std::size_t>(std::floor(pos));
          const std::size_t hi = std::min(lo + 1, v.size() - 1);
          return v[lo] + (pos - static_cast<double>(lo)) * (v[hi] - v[lo]);
        };
        s["mean"] = mean;
        s["std"] = v.size() > 1 ? std::sqrt(var / static_cast<double>(v.size() - 1)) : 0.0;
        s["p5"] = pct(0.05);
        s["p50"] = pct(0.5);
        s["p95"] = pct(0.95);
        s["min"] = v.front();
        s["max"] = v.back();
      }
      g["metrics"][m->name] = s;
    }
    j["groups"][name] = g;
  }
  return j.dump(2) + "\n";
}

namespace {

std::vector<RunRow> all_part_rows(const SweepPlan& plan, const std::filesystem::path& dir) {
  std::vector<RunRow> rows;
  std::error_code ec;
  const auto parts = dir / "parts";
  if (!std::filesystem::is_directory(parts, ec)) return rows;
  std::vector<std::filesystem::path> files;
  for (const auto& e : std::filesystem::directory_iterator(parts, ec))
    if (e.path().extension() == ".csv") files.push_back(e.path());
  std::sort(files.begin(), files.end());
  for (const auto& f : files) {
    auto r = read_rows(f, plan);
    rows.insert(rows.end(), std::make_move_iterator(r.begin()), std::make_move_iterator(r.end()));
  }
  return rows;
}

}  // namespace

std::vector<std::size_t> pending_runs(const SweepPlan& plan, const std::filesystem::path& dir,
                                      const SweepOptions& o) {
  std::vector<char> done(plan.total(), 0);
  if (o.resume)
    for (const auto& r : all_part_rows(plan, dir))
      if (r.index < done.size()) done[r.index] = 1;
  std::vector<std::size_t> out;
  if (!o.only.empty()) {
    for (std::size_t i : o.only)
      if (i < done.size()) out.push_back(i);
    return out;
  }
  for (std::size_t i = 0; i < done.size(); ++i)
    if (!done[i] && i % o.shards == o.shard) out.push_back(i);
  return out;
}

std::vector<RunRow> run_indices(const SweepPlan& plan, const std::vector<std::size_t>& indices,
                                const std::filesystem::path& dir, const SweepOptions& o) {
  std::error_code ec;
  std::filesystem::create_directories(dir / "parts", ec);
  const auto part = dir / "parts" / (o.part_tag + ".csv");
  std::FILE* f = std::fopen(part.c_str(), "ab");
  if (f == nullptr)
    throw io::WriteError(part.string() + ": cannot create (" + std::strerror(errno) + ")");
  std::vector<RunRow> rows;
  std::mutex lock;
  std::atomic<std::size_t> next{0};
  std::atomic<bool> failed{false};
  std::exception_ptr error;
  auto worker = [&] {
    for (std::size_t k; !failed && (k = next.fetch_add(1)) < indices.size();) {
      RunRow r = execute_run(plan, indices[k]);
      const std::string line = runs_csv_row(r);
      std::lock_guard<std::mutex> g(lock);
      if (failed) break;
      try {
        // a row counts as done once it is on the disk: a killed campaign keeps every one
        io::append_durably(f, part, line);
      } catch (...) {
        error = std::current_exception();
        failed = true;
        break;
      }
      rows.push_back(std::move(r));
      if (o.progress) o.progress(rows.size());
    }
  };
  std::vector<std::thread> pool;
  for (std::size_t t = 1; t < std::max<std::size_t>(1, o.threads); ++t) pool.emplace_back(worker);
  worker();
  for (auto& t : pool) t.join();
  const bool closed = std::fclose(f) == 0;
  if (error) std::rethrow_exception(error);
  if (!closed)
    throw io::WriteError(part.string() + ": cannot close (" + std::strerror(errno) + ")");
  return rows;
}

bool merge_sweep(const SweepPlan& plan, const std::filesystem::path& dir, std::size_t& done) {
  std::map<std::size_t, RunRow> by_index;
  for (auto& r : all_part_rows(plan, dir)) by_index.emplace(r.index, std::move(r));
  done = by_index.size();
  if (by_index.size() < plan.total()) return false;
  std::string csv = runs_csv_header(plan);
  std::vector<RunRow> rows;
  for (auto& [i, r] : by_index) {
    if (i >= plan.total()) continue;
    csv += runs_csv_row(r);
    rows.push_back(r);
  }
  io::write_file(dir / "runs.csv", csv);
  io::write_file(dir / "aggregate.json", aggregate_json(plan, rows));
  return true;
}

}  // namespace slung::campaign

namespace slung::campaign {

std::vector<RunRow> best_runs(std::vector<RunRow> rows, const std::string& metric, bool maximize,
                              std::size_t n) {
  const MetricInfo* info = nullptr;
  std::string names;
  for (const MetricInfo* m : metrics()) {
    if (metric == m->name) info = m;
    names += std::string(names.empty() ? "" : ", ") + m->name;
  }
  if (info == nullptr)
    throw io::ScenarioError("--best " + metric + ": not a campaign metric (" + names + ")");
  std::erase_if(rows, [&](const RunRow& r) {
    return r.status != "completed" || !std::isfinite(info->get(r.metrics));
  });
  std::stable_sort(rows.begin(), rows.end(), [&](const RunRow& a, const RunRow& b) {
    const double x = info->get(a.metrics), y = info->get(b.metrics);
    return maximize ? x > y : x < y;
  });
  if (rows.size() > n) rows.resize(n);
  return rows;
}

double estimate_run_seconds(const SweepPlan& plan, double probe_duration) {
  const Scenario base =
      io::parse_scenario(plan.scenario_text, plan.sets, plan.scenario_file.string(),
                         plan.scenario_file.stem().string(), plan.scenario_file.parent_path());
  return io::estimate_wall_seconds(base, probe_duration);
}

}  // namespace slung::campaign
