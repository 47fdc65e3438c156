#include "slung/io/analyze_job.hpp"

#include <chrono>
#include <cmath>
#include <cstdio>
#include <nlohmann/json.hpp>
#include <numbers>

#include "slung/analysis/loop_analysis.hpp"
#include "slung/io/atomic_file.hpp"
#include "slung/io/run_job.hpp"
#include "slung/io/scenario_yaml.hpp"

namespace slung::io {

namespace {

// JSON has no NaN or infinity: null for "not defined" and the string "inf" for unbounded
nlohmann::json number(double x) {
  if (std::isnan(x)) return nullptr;
  if (std::isinf(x)) return x > 0 ? "inf" : "-inf";
  return x;
}

std::string text_of(double x, const char* format) {
  if (std::isnan(x)) return "-";
  if (std::isinf(x)) return x > 0 ? "inf" : "-inf";
  char b[64];
  std::snprintf(b, sizeof b, format, x);
  return b;
}

std::vector<double> linspace(double a, double b, int n) {
  std::vector<double> v(n);
  for (int i = 0; i < n; ++i) v[i] = a + (b - a) * i / (n - 1);
  return v;
}

nlohmann::json mode_json(const SwingMode& m, double T) {
  const std::complex<double> s = std::log(m.z) / T;
  return {{"frequency_rad_s", m.frequency},   {"period_s", 2.0 * std::numbers::pi / m.frequency},
          {"damping_ratio", m.damping_ratio}, {"participation", m.participation},
          {"z", {m.z.real(), m.z.imag()}},    {"s", {s.real(), s.imag()}}};
}

}  // namespace

void check_analyze_request(const AnalyzeRequest& r) {
  if (!(std::abs(r.speed) <= kMaxAnalyzeSpeed))
    throw ScenarioError("--speed " + std::to_string(r.speed) + ": allowed a finite speed in [-" +
                        text_of(kMaxAnalyzeSpeed, "%g") + ", " + text_of(kMaxAnalyzeSpeed, "%g") +
                        "] m/s");
  if (r.map_points < kMinMapPoints || r.map_points > kMaxMapPoints)
    throw ScenarioError("--map-points " + std::to_string(r.map_points) + ": allowed [" +
                        std::to_string(kMinMapPoints) + ", " + std::to_string(kMaxMapPoints) +
                        "] (each map is points^2 linearizations)");
}

void check_tune_request(const TuneRequest& r) {
  auto factor = [](const char* option, double v) {
    if (!(v >= 1.0 && v <= kMaxTuneFactor))
      throw ScenarioError(std::string(option) + " " + std::to_string(v) + ": allowed [1, " +
                          text_of(kMaxTuneFactor, "%g") + "]");
  };
  factor("--gain-factor", r.gain_factor);
  factor("--delay-factor", r.delay_factor);
  if (!(r.cable_tolerance >= 0.0 && r.cable_tolerance < 0.9))
    throw ScenarioError("--cable-tolerance " + std::to_string(r.cable_tolerance) +
                        ": allowed [0, 0.9)");
}

namespace {

// the leg the loop is analyzed on: hover, or --speed along the route's first leg
LoopAnalysisOptions leg_options(const Config& config, const AnalyzeRequest& request) {
  LoopAnalysisOptions options;
  if (request.speed != 0.0) {
    if (config.controller.route.waypoints.empty())
      throw OutputError("--speed: the scenario has no route to take a leg from");
    const Vec3 leg =
        config.controller.route.waypoints.front() - config.controller.initial_position_N;
    const Vec3 horizontal(leg.x(), leg.y(), 0.0);
    if (horizontal.norm() < 1e-6)
      throw OutputError("--speed " + text_of(request.speed, "%g") +
                        ": the first leg of the route has no horizontal length (no direction to "
                        "fly at that speed)");
    options.velocity_N = request.speed * horizontal.normalized();
  }
  return options;
}

// the cost, from one linearization timed: the margins search G_d by bisection (about 12)
// and tau_d period by period both ways (2 tau_d / T), each map is points^2 (+ points)
void announce_cost(const Config& config, const LoopAnalysisOptions& options,
                   const AnalyzeRequest& request) {
  const auto t0 = std::chrono::steady_clock::now();
  (void)linearize_loop(config, options);
  const double one = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  const double periods =
      config.controller.damping.mode.feedback
          ? 2.0 * effective_feedback_delay(config.controller.damping) / config.control_period
          : 0.0;
  const auto points = static_cast<double>(request.map_points);
  const double n = 1.0 + 12.0 + periods + (request.map ? points * points + points : 0.0);
  request.on_estimate(one * n, static_cast<std::size_t>(n));
}

// --map: the stability map over (G_d, tau_d) with df, and the map over the true cable
void add_maps(const Config& config, const LoopAnalysis& a, const LoopAnalysisOptions& options,
              const AnalyzeRequest& request, nlohmann::json& j, std::string& r) {
  const SwingDampingParams& d = config.controller.damping;
  const double L = config.vehicle.system.load.length;
  if (d.mode.feedback) {
    const double G = d.feedback_gain, tau = a.model.feedback_delay;
    const std::vector<double> gains = linspace(0.0, 3.0 * G, request.map_points);
    const std::vector<double> delays = linspace(0.25 * tau, 2.0 * tau, request.map_points);
    const Eigen::MatrixXd rad = stability_map(config, gains, delays, options);
    nlohmann::json rows = nlohmann::json::array();
    for (int i = 0; i < rad.rows(); ++i) {
      nlohmann::json row = nlohmann::json::array();
      for (int k = 0; k < rad.cols(); ++k) row.push_back(number(rad(i, k)));
      rows.push_back(row);
    }
    j["stability_map"] = {{"gains", gains}, {"delays_s", delays}, {"spectral_radius", rows}};
    r += "  stability map over (G_d, tau_d): " + std::to_string(gains.size()) + " x " +
         std::to_string(delays.size()) + " points in analysis.json\n";
  }
  const std::vector<double> lengths = linspace(0.5 * L, 1.5 * L, request.map_points);
  nlohmann::json rows = nlohmann::json::array();
  for (const CablePoint& p : cable_map(config, lengths, options))
    rows.push_back({{"length_m", p.length},
                    {"spectral_radius", number(p.spectral_radius)},
                    {"swing_frequency_rad_s", number(p.swing.frequency)},
                    {"swing_damping_ratio", number(p.swing.damping_ratio)}});
  j["cable_map"] = rows;
  r += "  map over the true cable length " + text_of(0.5 * L, "%.2f") + ".." +
       text_of(1.5 * L, "%.2f") + " m in analysis.json\n";
}

// --check: the critical gain at three delays, predicted and simulated
void add_check(const Config& config, const LoopAnalysis& a, const LoopAnalysisOptions& options,
               const AnalyzeRequest& request, nlohmann::json& j, std::string& r) {
  const SwingDampingParams& d = config.controller.damping;
  const double T = config.control_period;
  char line[256];
  if (request.speed != 0.0) {
    r += "  check: by simulation at hover only (the leg is analyzed, not simulated)\n";
  } else {
    // the critical gain at three delays, predicted and simulated
    nlohmann::json rows = nlohmann::json::array();
    r += "  check against simulation (critical G_d, hover from a 2 deg swing):\n";
    for (double f : {0.75, 1.0, 1.25}) {
      LoopAnalysisOptions o = options;
      o.extra_delay = std::round((f - 1.0) * a.model.feedback_delay / T) * T;
      const LoopAnalysis b = analyze_loop(config, o);
      const double predicted = b.gain_margin * b.model.feedback_gain;
      // bisection on simulated runs about the prediction (half to twice it)
      const bool bounded = std::isfinite(b.gain_margin) && b.gain_margin > 0.0;
      const double simulated =
          simulated_gain_margin(config, o, bounded ? 0.5 * b.gain_margin : 0.25,
                                bounded ? 2.0 * b.gain_margin : 16.0, 0.0025) *
          d.feedback_gain;
      rows.push_back({{"delay_s", b.model.feedback_delay},
                      {"predicted_critical_gain", number(predicted)},
                      {"simulated_critical_gain", number(simulated)}});
      std::snprintf(line, sizeof line, "    tau_d %.2f s: predicted %s, simulated %s\n",
                    b.model.feedback_delay, text_of(predicted, "%.4f").c_str(),
                    text_of(simulated, "%.4f").c_str());
      r += line;
    }
    j["check"] = rows;
  }
}

}  // namespace

AnalyzeOutcome analyze_to_directory(const Scenario& scenario, const AnalyzeRequest& request,
                                    const std::filesystem::path& dir) {
  check_analyze_request(request);
  const Config config = resolve(scenario);
  const LoopAnalysisOptions options = leg_options(config, request);
  prepare_output_directory(dir);
  if (request.on_estimate) announce_cost(config, options, request);

  const LoopAnalysis a = analyze_loop(config, options);
  const double T = config.control_period;
  const double L = config.vehicle.system.load.length;
  const double w_p = pendulum_frequency(config.vehicle.system.gravity, L);
  const SwingDampingParams& d = config.controller.damping;
  AnalyzeOutcome out;
  out.valid = a.model.valid;
  out.stable = a.model.valid && a.stable;

  nlohmann::json j;
  j["scenario"] = scenario.name;
  j["controller"] = config.controller.type;
  j["damping_mode"] = to_string(d.mode);
  j["leg"] = {
      {"velocity_N", {options.velocity_N.x(), options.velocity_N.y(), options.velocity_N.z()}},
      {"kind", request.speed != 0.0 ? "constant_velocity" : "hover"}};
  j["control_period_s"] = T;
  j["valid"] = a.model.valid;
  j["why"] = a.model.why;
  j["notes"] = a.model.notes;
  j["pendulum_frequency_rad_s"] = w_p;
  std::string r;
  char line[256];
  std::snprintf(
      line, sizeof line, "%s: %s, damping %s, %s\n", scenario.name.c_str(),
      config.controller.type.c_str(), to_string(d.mode).c_str(),
      request.speed != 0.0 ? ("leg at " + text_of(request.speed, "%g") + " m/s").c_str() : "hover");
  r += line;
  write_file(dir / "scenario.yaml", scenario_to_yaml(scenario));
  if (!a.model.valid) {
    r += "not analyzed: " + a.model.why + "\n";
    write_file(dir / "analysis.json", j.dump(2) + "\n");
    out.report = r;
    return out;
  }
  const Eigen::VectorXd& x = a.model.x_star;
  j["states"] = a.model.state_names.size();
  j["operating_point"] = {{"phi_L_deg", x(6) * 180.0 / std::numbers::pi},
                          {"theta_L_deg", x(7) * 180.0 / std::numbers::pi},
                          {"position_offset_m", {x(0), x(1), x(2)}}};
  j["stable"] = a.stable;
  j["spectral_radius"] = a.spectral_radius;
  nlohmann::json eig = nlohmann::json::array();
  for (std::size_t i = 0; i < a.eigenvalues.size() && i < 24; ++i)
    eig.push_back({a.eigenvalues[i].real(), a.eigenvalues[i].imag()});
  j["eigenvalues_largest"] = eig;
  nlohmann::json all = nlohmann::json::array();
  for (const auto& z : a.eigenvalues) all.push_back({z.real(), z.imag()});
  j["eigenvalues"] = all;
  nlohmann::json modes = nlohmann::json::array();
  for (const auto& m : a.swing_modes) modes.push_back(mode_json(m, T));
  j["swing_modes"] = modes;
  j["feedback"] = {{"gain", a.model.feedback_gain},
                   {"delay_s", a.model.feedback_delay},
                   {"schedule_gain", a.model.schedule_gain}};
  j["margins"] = {{"gain_margin", number(a.gain_margin)},
                  {"gain_margin_db",
                   number(a.gain_margin > 0 ? 20.0 * std::log10(a.gain_margin) : std::nan(""))},
                  {"critical_gain", number(a.gain_margin * a.model.feedback_gain)},
                  {"delay_margin_s", number(a.delay_margin)},
                  {"delay_cut_margin_s", number(a.delay_cut_margin)}};

  std::snprintf(line, sizeof line, "  %zu states, spectral radius %.6f: %s\n",
                a.model.state_names.size(), a.spectral_radius, a.stable ? "stable" : "UNSTABLE");
  r += line;
  std::snprintf(line, sizeof line, "  free pendulum sqrt(g/L): %.4f rad/s (period %.3f s)\n", w_p,
                2.0 * std::numbers::pi / w_p);
  r += line;
  for (const auto& m : a.swing_modes) {
    std::snprintf(line, sizeof line,
                  "  swing mode: %.4f rad/s (period %.3f s), damping ratio %.4f\n", m.frequency,
                  2.0 * std::numbers::pi / m.frequency, m.damping_ratio);
    r += line;
  }
  if (d.mode.feedback) {
    std::snprintf(line, sizeof line,
                  "  delayed feedback G_d %.4g, tau_d %.3f s, schedule weight %.3f\n",
                  a.model.feedback_gain, a.model.feedback_delay, a.model.schedule_gain);
    r += line;
    r += "  gain margin " + text_of(a.gain_margin, "%.3f") + " (critical G_d " +
         text_of(a.gain_margin * a.model.feedback_gain, "%.4g") + "), delay margin +" +
         text_of(a.delay_margin, "%.2f") + " s / -" + text_of(a.delay_cut_margin, "%.2f") + " s\n";
  }
  for (const auto& n : a.model.notes) r += "  note: " + n + "\n";

  if (request.map) add_maps(config, a, options, request, j, r);
  if (request.check && d.mode.feedback) add_check(config, a, options, request, j, r);
  write_file(dir / "analysis.json", j.dump(2) + "\n");
  out.report = r;
  return out;
}

AnalyzeOutcome tune_to_directory(const Scenario& scenario, const TuneRequest& request,
                                 const std::filesystem::path& dir) {
  check_tune_request(request);
  const Config config = resolve(scenario);
  TuneOptions o;
  o.gain_factor = request.gain_factor;
  o.delay_factor = request.delay_factor;
  o.cable_tolerance = request.cable_tolerance;
  prepare_output_directory(dir);
  const TuneResult t = tune_damping(config, o);
  AnalyzeOutcome out;
  out.valid = t.found;
  out.stable = t.found && t.after.stable;
  const DampingMode& mode = config.controller.damping.mode;
  const double T = config.control_period;
  nlohmann::json j;
  j["scenario"] = scenario.name;
  j["damping_mode"] = to_string(mode);
  j["found"] = t.found;
  j["why"] = t.why;
  j["required"] = {{"stable_at_gain_factor", o.gain_factor},
                   {"stable_at_delay_factor", o.delay_factor},
                   {"stable_with_cable_within", o.cable_tolerance}};
  j["grid"] = {{"gains", o.gains},
               {"delay_fractions_of_swing_period", o.delay_fractions},
               {"linearizations", t.evaluated},
               {"better_damped_but_rejected", t.rejected}};
  auto summary = [&](const LoopAnalysis& a) {
    nlohmann::json m;
    m["stable"] = a.model.valid && a.stable;
    m["spectral_radius"] = number(a.model.valid ? a.spectral_radius : std::nan(""));
    m["feedback_gain"] = a.model.feedback_gain;
    m["feedback_delay_s"] = a.model.feedback_delay;
    m["gain_margin"] = number(a.gain_margin);
    m["delay_margin_s"] = number(a.delay_margin);
    nlohmann::json modes = nlohmann::json::array();
    for (const auto& s : a.swing_modes) modes.push_back(mode_json(s, T));
    m["swing_modes"] = modes;
    return m;
  };
  std::string r;
  char line[256];
  std::snprintf(line, sizeof line, "%s: tuning damping %s for the vehicle\n", scenario.name.c_str(),
                to_string(mode).c_str());
  r += line;
  if (!t.found) {
    r += "  nothing chosen: " + t.why + "\n";
    write_file(dir / "tune.json", j.dump(2) + "\n");
    out.report = r;
    return out;
  }
  j["before"] = summary(t.before);
  j["after"] = summary(t.after);
  j["plain_swing_mode"] = mode_json(t.plain_swing, T);
  j["chosen"] = {{"damping.feedback_gain", t.feedback_gain},
                 {"damping.feedback_delay", t.feedback_delay},
                 {"damping.frequency", t.shaper_frequency},
                 {"damping.zeta", t.shaper_zeta},
                 {"shaper_from", t.shaper_from_feedback_loop ? "the swing mode with the feedback on"
                                                             : "the swing mode without feedback "
                                                               "(the schedule holds it off in "
                                                               "motion, or there is none)"}};
  Scenario tuned = scenario;
  tuned.damping.omega_n = t.shaper_frequency;
  tuned.damping.zeta = t.shaper_zeta;
  if (mode.feedback) {
    tuned.damping.feedback_gain = t.feedback_gain;
    tuned.damping.feedback_delay = t.feedback_delay;
  }
  // dfm's washout at auto follows damping.frequency: pinned to what the loop was tuned with
  if (mode.motion) tuned.damping.motion_washout = config.controller.damping.motion_washout;
  auto least = [](const LoopAnalysis& a) {
    return a.swing_modes.empty() ? std::nan("") : a.swing_modes.front().damping_ratio;
  };
  std::snprintf(
      line, sizeof line,
      "  the loop's swing mode without feedback: %.4f rad/s, damping ratio %.4f "
      "(free pendulum %.4f rad/s)\n",
      t.plain_swing.frequency, t.plain_swing.damping_ratio,
      pendulum_frequency(config.vehicle.system.gravity, config.vehicle.system.load.length));
  r += line;
  if (mode.feedback) {
    std::snprintf(line, sizeof line,
                  "  configured: G_d %.4g, tau_d %.3f s: swing damping %.4f, gain margin %s, "
                  "delay margin +%s s\n",
                  t.before.model.feedback_gain, t.before.model.feedback_delay, least(t.before),
                  text_of(t.before.gain_margin, "%.3f").c_str(),
                  text_of(t.before.delay_margin, "%.2f").c_str());
    r += line;
    std::snprintf(line, sizeof line,
                  "  tuned:      G_d %.4g, tau_d %.3f s: swing damping %.4f, gain margin %s, "
                  "delay margin +%s s\n",
                  t.feedback_gain, t.feedback_delay, least(t.after),
                  text_of(t.after.gain_margin, "%.3f").c_str(),
                  text_of(t.after.delay_margin, "%.2f").c_str());
    r += line;
    std::snprintf(line, sizeof line,
                  "  kept: stable at %.3g x G_d, at %.3g x tau_d and with the cable %.0f %% "
                  "shorter or longer (%d linearizations, %d better-damped candidates failed a "
                  "margin or could not be linearized)\n",
                  o.gain_factor, o.delay_factor, 100.0 * o.cable_tolerance, t.evaluated,
                  t.rejected);
    r += line;
  }
  std::snprintf(line, sizeof line,
                "  shaper: damping.frequency %.4f rad/s, damping.zeta %.4f (%s)\n",
                t.shaper_frequency, t.shaper_zeta,
                t.shaper_from_feedback_loop ? "the swing mode with the feedback on"
                                            : "the swing mode without feedback");
  r += line;
  write_file(dir / "tuned.yaml", scenario_to_yaml(tuned));
  write_file(dir / "tune.json", j.dump(2) + "\n");
  out.report = r;
  return out;
}

}  // namespace slung::io
