#include <cmath>
#include <nlohmann/json.hpp>

#include "slung/io/run_job.hpp"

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
  j["tracking_error_mean_m"] = m.tracking_error_mean_m;
  j["tracking_error_max_m"] = m.tracking_error_max_m;
  j["tracking_error_rms_m"] = m.tracking_error_rms_m;
  j["final_position_error_m"] = m.final_position_error_m;
  j["swing_peak_deg"] = m.swing_peak_deg;
  j["swing_rms_deg"] = m.swing_rms_deg;
  j["wind_estimate_error_N"] = m.wind_estimate_error_N;
  j["swing_residual_rms_deg"] = finite_or_null(m.swing_residual_rms_deg);
  j["swing_residual_max_deg"] = finite_or_null(m.swing_residual_max_deg);
  j["swing_settle_time_s"] = finite_or_null(m.swing_settle_time_s);
  j["reference_speed_peak_mps"] = m.reference_speed_peak_mps;
  j["arrival_time_nominal_s"] = finite_or_null(m.arrival_time_nominal_s);
  j["arrival_time_reference_s"] = finite_or_null(m.arrival_time_reference_s);
  j["arrival_lag_s"] = finite_or_null(m.arrival_lag_s);
  j["damping_mode"] = to_string(s.damping.mode);
  j["controller_faults"] = m.controller_faults;
  j["samples"] = m.samples;
  j["wall_time_s"] = m.wall_time_s;
  j["realtime_factor"] = finite_or_null(m.realtime_factor);
  j["duration_s"] = s.simulation.duration;
  j["control_rate_hz"] = s.simulation.control_rate;
  j["plant_rate_hz"] = s.simulation.plant_rate;
  j["final_waypoint_m"] = {s.route.waypoints.back().x(), s.route.waypoints.back().y(),
                           s.route.waypoints.back().z()};
  const Vec3 w = mean_wind_force(s);
  j["wind_mean_N"] = {w.x(), w.y(), w.z()};
  return j.dump(2) + "\n";
}

}  // namespace slung::io
