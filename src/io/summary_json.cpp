#include <cmath>
#include <nlohmann/json.hpp>

#include "slung/io/run_job.hpp"
#include "slung/sim/config.hpp"

namespace slung::io {

const char* version() { return SLUNG_VERSION; }

std::string summary_json(const Scenario& s, const RunMetrics& m) {
  auto finite_or_null = [](double v) {
    return std::isfinite(v) ? nlohmann::json(v) : nlohmann::json();
  };
  nlohmann::json j;
  j["slung_version"] = SLUNG_VERSION;
  j["scenario"] = s.name;
  j["description"] = s.description;
  j["status"] = to_string(m.status);
  j["status_reason"] = m.status_reason;
  j["status_time_s"] = finite_or_null(m.status_time_s);
  // a run that did not complete: its metrics are null (they describe no finished run)
  const bool completed = m.status == RunStatus::kCompleted;
  for (const MetricInfo& info : metric_table()) {
    j[info.name] = completed || !info.result ? finite_or_null(info.get(m)) : nlohmann::json();
  }
  j["damping_mode"] = to_string(s.damping.mode);
  j["controller"] = s.controller_type;
  j["duration_s"] = s.simulation.duration;
  j["control_rate_hz"] = s.simulation.control_rate;
  j["plant_rate_hz"] = s.simulation.plant_rate;
  const Vec3 goal = s.route.waypoints.back();
  j["final_waypoint_m"] = {goal.x(), goal.y(), goal.z()};
  const Vec3 w = mean_wind_force(s);
  j["wind_mean_N"] = {w.x(), w.y(), w.z()};
  return j.dump(2) + "\n";
}

}  // namespace slung::io
