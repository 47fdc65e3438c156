#include "slung/analysis/loop_analysis.hpp"

#include <Eigen/Eigenvalues>
#include <algorithm>
#include <cmath>
#include <limits>
#include <numbers>

#include "slung/estimation/swing_load_estimator.hpp"
#include "slung/shaping/delayed_feedback.hpp"
#include "slung/shaping/swing_damping.hpp"
#include "slung/sim/simulator.hpp"

namespace slung {

namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
constexpr double kInf = std::numeric_limits<double>::infinity();

// the loop's state as numbers, positions relative to the reference's position (origin)
class StateReader final : public StateVisitor {
 public:
  StateReader(const Vec3& origin, bool with_names) : origin_(origin), names_(with_names) {}
  void visit(const std::string& name, int index, double* data, int size, StateKind kind) override {
    if (kind == StateKind::kHeld) {
      held.insert(held.end(), data, data + size);
      return;
    }
    for (int i = 0; i < size; ++i) {
      values.push_back(kind == StateKind::kPositionN ? data[i] - origin_(i % 3) : data[i]);
      if (!names_) continue;
      std::string label = name;
      if (index >= 0) label.append("(k-").append(std::to_string(index + 1)).append(")");
      if (size > 1) label.append("[").append(std::to_string(i)).append("]");
      names.push_back(std::move(label));
    }
  }
  bool writes() const override { return false; }
  std::vector<double> values, held;
  std::vector<std::string> names;

 private:
  Vec3 origin_;
  bool names_;
};

class StateWriter final : public StateVisitor {
 public:
  StateWriter(const Eigen::VectorXd& x, const Vec3& origin) : x_(x), origin_(origin) {}
  void visit(const std::string&, int, double* data, int size, StateKind kind) override {
    if (kind == StateKind::kHeld) return;
    for (int i = 0; i < size; ++i, ++next_) {
      if (next_ >= x_.size()) {
        ok_ = false;
        return;
      }
      data[i] = kind == StateKind::kPositionN ? x_(next_) + origin_(i % 3) : x_(next_);
    }
  }
  bool writes() const override { return true; }
  bool ok() const { return ok_ && next_ == x_.size(); }

 private:
  const Eigen::VectorXd& x_;
  Vec3 origin_;
  Eigen::Index next_ = 0;
  bool ok_ = true;
};

// The configuration as the analysis flies it: gusts, noise, quantization, dropouts and the
// identify-first hold are disturbances or start-up, not the loop.
Config quiet(Config c) {
  c.vehicle.wind.turbulence.wind_speed_20ft = 0.0;
  SensorParams& s = c.sensors;
  s.gnss.position_noise = s.gnss.velocity_noise = 0.0;
  s.encoders.noise = s.encoders.resolution = 0.0;
  s.encoders.dropout_start = s.encoders.dropout_end = -1.0;
  s.payload.position_noise = s.payload.velocity_noise = 0.0;
  s.imu.accel_noise = s.imu.accel_bias = s.imu.accel_bias_drift = 0.0;
  s.imu.gyro_noise = s.imu.gyro_bias = s.imu.gyro_bias_drift = 0.0;
  SwingLoadEstimatorParams& e =
      c.controller.estimator.params.get<SwingLoadEstimatorParams>(kSwingEstimatorKey);
  e.identify_first = 0.0;
  return c;
}

// control periods over which every slower sampling repeats (at most `longest` [s]); 0: none
int common_period(const std::vector<double>& periods, double T, double longest) {
  const int most = std::max(1, static_cast<int>(std::floor(longest / T + 1e-9)));
  for (int M = 1; M <= most; ++M) {
    bool whole = true;
    for (double P : periods) {
      const double n = M * T / P;  // samples in M periods
      whole = whole && std::abs(n - std::round(n)) < 1e-6;
    }
    if (whole) return M;
  }
  return 0;
}

// The closed loop as the simulator flies it (the FlightController and the SimulatedVehicle
// through a ClosedLoop) on the leg r(t) = r0 + V t, stepped `lift` control periods at a time.
// Its state: what the parts' visit_state() name; everything else (the reference, shapers,
// counters, covariances, identified parameters) is held as it is at the loop's instant.
class AnalysisLoop {
 public:
  AnalysisLoop(const Config& config, const Vec3& velocity_N)
      : config_(config),
        controller_(std::make_unique<FlightController>(config_.controller)),
        vehicle_(config_.vehicle, config_.sensors, config_.control_period),
        T_(config_.control_period),
        V_(velocity_N),
        r0_(config_.controller.initial_position_N) {
    controller_->fly_reference(r0_, V_, 0.0);
  }
  AnalysisLoop(const AnalysisLoop& o)
      : config_(o.config_),
        controller_(o.controller_->copy()),
        vehicle_(o.vehicle_),
        T_(o.T_),
        V_(o.V_),
        r0_(o.r0_),
        k_(o.k_),
        lift_(o.lift_) {}
  AnalysisLoop& operator=(const AnalysisLoop&) = delete;

  bool copyable() const { return controller_ && controller_->copy() != nullptr; }
  FlightController& controller() { return *controller_; }
  void set_lift(int lift) { lift_ = lift; }
  int lift() const { return lift_; }
  const Config& config() const { return config_; }

  // held: what the state is linearized at (kHeld), appended after it
  Eigen::VectorXd state(std::vector<std::string>* names = nullptr, bool held = false) {
    StateReader r(origin(), names != nullptr);
    visit(r);
    if (names) *names = std::move(r.names);
    if (held) r.values.insert(r.values.end(), r.held.begin(), r.held.end());
    return Eigen::Map<const Eigen::VectorXd>(r.values.data(),
                                             static_cast<Eigen::Index>(r.values.size()));
  }
  bool set_state(const Eigen::VectorXd& x) {
    StateWriter w(x, origin());
    visit(w);
    return w.ok();
  }
  // `lift` control periods on; false if a step refused its input or left finite numbers
  bool advance() {
    ClosedLoop loop(*controller_, vehicle_, T_, std::numeric_limits<std::size_t>::max() / 2);
    loop.start_at(k_);
    for (int i = 0; i < lift_; ++i) {
      const StepRecord& rec = loop.step();
      const ControlStatus s = rec.control.status;
      if (loop.stopped() || (s != ControlStatus::kOk && s != ControlStatus::kForceLimited))
        return false;
      force_limited_ = force_limited_ || s == ControlStatus::kForceLimited;
      schedule_gain_ = rec.schedule_gain;
    }
    k_ += static_cast<std::size_t>(lift_);
    return true;
  }
  // the map x -> x' over one lift from this loop's instant (the loop itself unchanged)
  bool map(const Eigen::VectorXd& x, Eigen::VectorXd& out) {
    AnalysisLoop work(*this);
    if (!work.set_state(x) || !work.advance()) return false;
    out = work.state();
    force_limited_ = force_limited_ || work.force_limited_;
    schedule_gain_ = work.schedule_gain_;
    return out.size() == x.size() && out.allFinite();
  }
  bool force_limited() const { return force_limited_; }
  void clear_force_limited() { force_limited_ = false; }
  double schedule_gain() const { return schedule_gain_; }

 private:
  Vec3 origin() const { return r0_ + V_ * (static_cast<double>(k_) * T_); }
  // a payload receiver no part reads is held with the rest (on a leg its held sample would
  // move with no fixed point between its samples)
  void visit(StateVisitor& v) {
    vehicle_.visit_state(v, controller_->controller().reads_payload());
    controller_->visit_state(v);
  }

  Config config_;
  std::unique_ptr<FlightController> controller_;
  SimulatedVehicle vehicle_;
  double T_;
  Vec3 V_, r0_;
  std::size_t k_ = 0;
  int lift_ = 1;
  bool force_limited_ = false;
  double schedule_gain_ = 0.0;
};

bool jacobian(AnalysisLoop& loop, const Eigen::VectorXd& x, double eps, Eigen::MatrixXd& A) {
  const Eigen::Index n = x.size();
  A.resize(n, n);
  Eigen::VectorXd xp = x, xm = x, fp, fm;
  for (Eigen::Index i = 0; i < n; ++i) {
    const double h = eps * std::max(1.0, std::abs(x(i)));
    xp(i) = x(i) + h;
    xm(i) = x(i) - h;
    if (!loop.map(xp, fp) || !loop.map(xm, fm)) return false;
    A.col(i) = (fp - fm) / (2.0 * h);
    xp(i) = xm(i) = x(i);
  }
  return true;
}

// Newton's method on x = f(x) from x (the operating point exists also where the loop is
// unstable)
bool newton(AnalysisLoop& loop, const LoopAnalysisOptions& o, Eigen::VectorXd& x,
            std::string& why) {
  Eigen::VectorXd next;
  Eigen::MatrixXd A;
  for (int it = 0; it < 8; ++it) {
    if (!loop.map(x, next)) {
      why = "the loop with the delayed feedback left finite numbers at its operating point";
      return false;
    }
    const Eigen::VectorXd r = next - x;
    if (r.lpNorm<Eigen::Infinity>() < 1e-10) return true;
    if (!jacobian(loop, x, o.epsilon, A)) {
      why = "the loop left finite numbers while linearized";
      return false;
    }
    const Eigen::MatrixXd M = A - Eigen::MatrixXd::Identity(x.size(), x.size());
    x -= M.colPivHouseholderQr().solve(r);
  }
  if (!loop.map(x, next) || (next - x).lpNorm<Eigen::Infinity>() > 1e-8) {
    why = "no steady operating point (Newton's method did not converge)";
    return false;
  }
  return true;
}

// the steady operating point from rest: settle with the feedback off (the loop the feedback
// is added to) for at least the time the reference-side parts take (blends, the schedule's
// window), then Newton's method with it on
bool settle(AnalysisLoop& loop, const LoopAnalysisOptions& o, Eigen::VectorXd& x,
            std::string& why) {
  const Config& c = loop.config();
  const double T = c.control_period;
  const SwingDampingParams& d = c.controller.damping;
  const double at_least = std::max(o.settle_time, d.switch_time + d.sigmoid.window + 1.0);
  loop.controller().scale_feedback(0.0);
  Eigen::VectorXd all = loop.state(nullptr, true);
  const int lift = loop.lift();
  // until the state and what is held have stopped changing (a covariance may take minutes)
  const int most = static_cast<int>(std::ceil(std::max(at_least, 600.0) / T));
  for (int k = 0; k * lift < most; ++k) {
    if (!loop.advance()) {
      why = "the loop without the delayed feedback left finite numbers while settling";
      return false;
    }
    Eigen::VectorXd next = loop.state(nullptr, true);
    const double change = (next - all).lpNorm<Eigen::Infinity>();
    all.swap(next);
    if (change < 1e-11 && (k + 1) * lift * T >= at_least) break;
  }
  x = loop.state();
  loop.controller().scale_feedback(1.0);
  return newton(loop, o, x, why);
}

// A linearized loop, with the loop at its operating point (the start of another
// linearization of the same configuration but for the feedback's gain and delay).
struct Linearized {
  LoopModel model;
  std::shared_ptr<AnalysisLoop> loop;
};

// the feedback's gain and delay in the loop: the configured ones, scaled and moved by the
// options (delays in whole periods, at least one)
void feedback_in_loop(const Config& config, const LoopAnalysisOptions& o, double& gain,
                      double& delay) {
  const double T = config.control_period;
  const SwingDampingParams& d = config.controller.damping;
  const double tau = static_cast<double>(delay_steps_for(effective_feedback_delay(d), T)) * T;
  delay = std::max(1.0, std::round((tau + o.extra_delay) / T)) * T;
  gain = d.feedback_gain * o.gain_scale;
}

// from: a linearization of the same configuration but for the feedback's gain and delay,
// whose loop starts Newton's method
Linearized linearize(const Config& configured, const LoopAnalysisOptions& o,
                     const Linearized* from = nullptr) {
  Linearized out;
  LoopModel& m = out.model;
  const Config config = quiet(configured);
  const double T = config.control_period;
  m.period = T;
  const bool feedback = config.controller.damping.mode.feedback;
  double gain = 0.0, delay = 0.0;
  feedback_in_loop(config, o, gain, delay);
  const bool warm = from && from->loop && from->model.valid;
  try {
    out.loop = warm ? std::make_shared<AnalysisLoop>(*from->loop)
                    : std::make_shared<AnalysisLoop>(config, o.velocity_N);
  } catch (const std::exception& e) {
    m.why = e.what();
    return out;
  }
  AnalysisLoop& loop = *out.loop;
  if (!loop.copyable()) {
    m.why = "controller.type " + config.controller.type + " or estimator.type " +
            config.controller.estimator.type +
            " cannot be copied (clone()), which the loop analysis needs";
    return out;
  }
  if (feedback && !loop.controller().set_feedback(gain, delay)) {
    m.why = "the delayed feedback refused G_d = " + std::to_string(gain) +
            ", tau_d = " + std::to_string(delay) + " s";
    return out;
  }
  // the slower samplings the loop reads: the map spans a whole number of each (a payload
  // receiver only for a controller that reads it; an unread one changes nothing in the loop)
  std::vector<double> periods;
  const SensorParams& s = config.sensors;
  const Controller& law = loop.controller().controller();
  if (s.enabled) {
    for (double rate : {s.gnss.rate, s.encoders.rate, s.imu.enabled ? s.imu.rate : 0.0,
                        s.payload.enabled && law.reads_payload() ? s.payload.rate : 0.0})
      if (rate > 0.0 && rate < 1.0 / T - 1e-9) periods.push_back(1.0 / rate);
  }
  const double sampled = law.sample_period();
  if (sampled > T + 1e-12) periods.push_back(sampled);
  const int lift = common_period(periods, T, 0.5);
  if (lift == 0) {
    m.why =
        "the sensors' and the controller's sample periods have no common multiple of at "
        "most 0.5 s";
    return out;
  }
  loop.set_lift(lift);
  m.lift = lift;
  m.period = lift * T;
  m.feedback_gain = feedback ? gain : 0.0;
  m.feedback_delay = feedback ? delay : 0.0;
  if (s.enabled)
    m.notes.push_back("sensor noise and encoder quantization are disturbances: left out");
  if (lift > 1)
    m.notes.push_back("sampled below the control rate: A spans " + std::to_string(lift) +
                      " control periods");
  if (configured.vehicle.wind.turbulence.wind_speed_20ft > 0.0)
    m.notes.push_back("gusts are a disturbance: linearized in the mean wind");
  if (warm) {
    m.x_star = loop.state(&m.state_names);
    if (!newton(loop, o, m.x_star, m.why)) return out;
  } else {
    if (!settle(loop, o, m.x_star, m.why)) return out;
    (void)loop.state(&m.state_names);
  }
  loop.clear_force_limited();
  if (!jacobian(loop, m.x_star, o.epsilon, m.A)) {
    m.why = "the loop left finite numbers while linearized";
    return out;
  }
  Eigen::VectorXd next;
  (void)loop.map(m.x_star, next);
  m.schedule_gain = feedback ? loop.schedule_gain() : 0.0;
  (void)loop.set_state(m.x_star);  // the next linearization starts here
  // states that never reach the plant (a receiver's held sample and delay line that no part
  // reads) are outside the loop: A is block triangular about them, so the rest keeps its
  // eigenvalues, and they are left out. What reaches the plant: its own states (the first
  // ten) and, back through A, every state that moves one that does.
  const Eigen::Index n_all = m.A.cols();
  std::vector<char> reaches(static_cast<std::size_t>(n_all), 0);
  std::vector<Eigen::Index> frontier;
  for (Eigen::Index i = 0; i < std::min<Eigen::Index>(10, n_all); ++i) {
    reaches[static_cast<std::size_t>(i)] = 1;
    frontier.push_back(i);
  }
  while (!frontier.empty()) {
    const Eigen::Index j = frontier.back();
    frontier.pop_back();
    for (Eigen::Index i = 0; i < n_all; ++i)
      if (!reaches[static_cast<std::size_t>(i)] && std::abs(m.A(j, i)) > 1e-12) {
        reaches[static_cast<std::size_t>(i)] = 1;
        frontier.push_back(i);
      }
  }
  std::vector<Eigen::Index> keep;
  for (Eigen::Index i = 0; i < n_all; ++i)
    if (reaches[static_cast<std::size_t>(i)]) keep.push_back(i);
  const auto dropped = static_cast<std::size_t>(m.A.cols()) - keep.size();
  if (dropped > 0) {
    Eigen::MatrixXd A(keep.size(), keep.size());
    Eigen::VectorXd x(keep.size());
    std::vector<std::string> names;
    for (std::size_t a = 0; a < keep.size(); ++a) {
      x(static_cast<Eigen::Index>(a)) = m.x_star(keep[a]);
      names.push_back(m.state_names[static_cast<std::size_t>(keep[a])]);
      for (std::size_t b = 0; b < keep.size(); ++b)
        A(static_cast<Eigen::Index>(a), static_cast<Eigen::Index>(b)) = m.A(keep[a], keep[b]);
    }
    m.A = std::move(A);
    m.x_star = std::move(x);
    m.state_names = std::move(names);
    m.notes.push_back(std::to_string(dropped) +
                      " states that never reach the plant (read by no part): outside the loop");
  }
  if (loop.force_limited())
    m.notes.push_back("the force is at its limit at the operating point (saturated)");
  m.valid = true;
  return out;
}

double radius_of(const Eigen::MatrixXd& A) {
  const Eigen::EigenSolver<Eigen::MatrixXd> es(A, false);
  if (es.info() != Eigen::Success) return kNaN;
  return es.eigenvalues().cwiseAbs().maxCoeff();
}

// the first value in (lo, hi] where stable(x) turns false, given stable(lo); bisection to tol
template <class F>
double crossing(F&& stable, double lo, double hi, double tol) {
  if (stable(hi)) return kInf;
  while (hi - lo > tol) {
    const double mid = 0.5 * (lo + hi);
    (stable(mid) ? lo : hi) = mid;
  }
  return 0.5 * (lo + hi);
}

}  // namespace

namespace {
LoopAnalysis analyze_from(const Config& config, const LoopAnalysisOptions& options, bool margins,
                          const Linearized* from, Linearized* linearized = nullptr);
}  // namespace

LoopModel linearize_loop(const Config& config, const LoopAnalysisOptions& options) {
  return linearize(config, options).model;
}

double loop_spectral_radius(const Config& config, const LoopAnalysisOptions& options) {
  const LoopModel m = linearize(config, options).model;
  return m.valid ? radius_of(m.A) : kNaN;
}

LoopAnalysis analyze_loop(const Config& config, const LoopAnalysisOptions& options, bool margins) {
  return analyze_from(config, options, margins, nullptr);
}

namespace {

LoopAnalysis analyze_from(const Config& config, const LoopAnalysisOptions& options, bool margins,
                          const Linearized* from, Linearized* linearized) {
  LoopAnalysis r;
  Linearized here = linearize(config, options, from);
  r.model = here.model;
  r.gain_margin = r.delay_margin = r.delay_cut_margin = kNaN;
  if (!r.model.valid) return r;
  const Eigen::EigenSolver<Eigen::MatrixXd> es(r.model.A, true);
  if (es.info() != Eigen::Success) {
    r.model.valid = false;
    r.model.why = "the eigenvalue solver failed";
    return r;
  }
  const Eigen::VectorXcd z = es.eigenvalues();
  std::vector<int> order(z.size());
  for (int i = 0; i < z.size(); ++i) order[i] = i;
  std::sort(order.begin(), order.end(),
            [&](int a, int b) { return std::abs(z(a)) > std::abs(z(b)); });
  for (int i : order) r.eigenvalues.push_back(z(i));
  r.spectral_radius = std::abs(z(order.front()));
  r.stable = r.spectral_radius < 1.0;

  // swing modes: complex pairs whose plant part is mostly the load angles, near the
  // pendulum's frequency
  const double L = config.vehicle.system.load.length;
  const double w_p = pendulum_frequency(config.vehicle.system.gravity, L);
  const double T = r.model.period;
  for (int i : order) {
    if (z(i).imag() <= 1e-9) continue;
    const std::complex<double> s = std::log(z(i)) / T;
    const double w = std::abs(s);
    if (w < 0.3 * w_p || w > 3.0 * w_p) continue;
    const Eigen::VectorXcd v = es.eigenvectors().col(i).head(10);
    const double angles =
        std::norm(v(6)) + std::norm(v(7)) + (std::norm(v(8)) + std::norm(v(9))) / (w * w);
    const double position =
        (v.head(3).squaredNorm() + v.segment(3, 3).squaredNorm() / (w * w)) / (L * L);
    const double share = angles / (angles + position);
    if (share < 0.5) continue;
    r.swing_modes.push_back(SwingMode{z(i), w, -s.real() / w, share});
  }
  std::sort(r.swing_modes.begin(), r.swing_modes.end(), [](const SwingMode& a, const SwingMode& b) {
    return a.damping_ratio < b.damping_ratio;
  });
  if (r.swing_modes.size() > 2) r.swing_modes.resize(2);

  if (margins && config.controller.damping.mode.feedback) {
    auto stable_at = [&](double gain_scale, double extra) {
      LoopAnalysisOptions o = options;
      o.gain_scale = options.gain_scale * gain_scale;
      o.extra_delay = options.extra_delay + extra;
      const LoopModel m = linearize(config, o, &here).model;
      return m.valid && radius_of(m.A) < 1.0;
    };
    if (r.stable) {
      r.gain_margin = crossing([&](double k) { return stable_at(k, 0.0); }, 1.0, 16.0, 0.005);
      // delays move in whole periods: search step by step up to one more tau_d
      const double tau = r.model.feedback_delay;
      const double dt = config.control_period;
      r.delay_margin = kInf;
      for (double e = dt; e <= tau + 1e-9; e += dt)
        if (!stable_at(1.0, e)) {
          r.delay_margin = e;
          break;
        }
      r.delay_cut_margin = tau - dt;  // stable down to one period unless found otherwise
      for (double e = dt; e <= tau - dt + 1e-9; e += dt)
        if (!stable_at(1.0, -e)) {
          r.delay_cut_margin = e - dt;
          break;
        }
    } else {
      // how far the gain must come down to be stable (the margin is < 1)
      r.gain_margin = stable_at(0.0, 0.0)
                          ? crossing([&](double g) { return stable_at(g, 0.0); }, 0.0, 1.0, 0.005)
                          : 0.0;
      r.delay_margin = 0.0;
      r.delay_cut_margin = 0.0;
    }
  }
  if (linearized) *linearized = std::move(here);
  return r;
}

}  // namespace

Eigen::MatrixXd stability_map(const Config& config, const std::vector<double>& gains,
                              const std::vector<double>& delays,
                              const LoopAnalysisOptions& options) {
  Eigen::MatrixXd out(gains.size(), delays.size());
  LoopAnalysisOptions o = options;
  o.gain_scale = 1.0;
  o.extra_delay = 0.0;
  // every point from the configured loop's operating point (the same loop but for G_d, tau_d)
  const Linearized base = linearize(config, o);
  for (std::size_t j = 0; j < delays.size(); ++j)
    for (std::size_t i = 0; i < gains.size(); ++i) {
      Config c = config;
      c.controller.damping.feedback_gain = gains[i];
      c.controller.damping.feedback_delay = delays[j];
      const LoopModel m = linearize(c, o, &base).model;
      out(i, j) = m.valid ? radius_of(m.A) : kNaN;
    }
  return out;
}

std::vector<CablePoint> cable_map(const Config& config, const std::vector<double>& lengths,
                                  const LoopAnalysisOptions& options) {
  std::vector<CablePoint> out;
  for (double L : lengths) {
    Config c = config;
    c.vehicle.system.load.length = L;
    const LoopAnalysis a = analyze_loop(c, options, false);
    CablePoint p;
    p.length = L;
    p.spectral_radius = a.model.valid ? a.spectral_radius : kNaN;
    if (!a.swing_modes.empty()) p.swing = a.swing_modes.front();
    out.push_back(p);
  }
  return out;
}

double simulated_swing_growth(const Config& config, const LoopAnalysisOptions& options,
                              double duration, double initial_swing_deg) {
  Config c = config;
  const double T = c.control_period;
  SwingDampingParams& d = c.controller.damping;
  if (d.mode.feedback) {
    const double tau = static_cast<double>(delay_steps_for(effective_feedback_delay(d), T)) * T;
    d.feedback_delay = std::max(T, tau + options.extra_delay);
    d.feedback_gain *= options.gain_scale;
  }
  // hold the start: one waypoint there, a small swing, no gusts, no noise
  c.controller.route.waypoints = {c.controller.initial_position_N};
  c.controller.route.start_delay = 0.0;
  const double a = initial_swing_deg * std::numbers::pi / 180.0 / std::sqrt(2.0);
  c.vehicle.initial.load = LoadAngles{a, a, 0.0, 0.0};
  c.controller.initial_load = c.vehicle.initial.load;
  c.vehicle.wind.turbulence.wind_speed_20ft = 0.0;
  c.sensors.gnss.position_noise = c.sensors.gnss.velocity_noise = 0.0;
  c.sensors.encoders.noise = c.sensors.encoders.resolution = 0.0;
  c.sensors.payload.position_noise = c.sensors.payload.velocity_noise = 0.0;
  c.steps = static_cast<std::size_t>(std::round(duration / T));
  Simulator sim(c);
  const std::size_t n = c.steps + 1;
  std::vector<Vec2> angles;
  angles.reserve(n);
  while (!sim.done()) {
    const StepRecord& rec = sim.step();
    const Vec2 x(rec.load.phi, rec.load.theta);
    if (!x.allFinite() || swing_angle(rec.plant) > 0.5 * std::numbers::pi) return kInf;
    angles.push_back(x);
  }
  auto deviation = [&](std::size_t from, std::size_t to) {
    Vec2 mean = Vec2::Zero();
    for (std::size_t k = from; k < to; ++k) mean += angles[k];
    mean /= static_cast<double>(to - from);
    double out = 0.0;
    for (std::size_t k = from; k < to; ++k) out = std::max(out, (angles[k] - mean).norm());
    return out;
  };
  const std::size_t q = angles.size() / 4;
  // against the initial swing (its first two pendulum periods): a loop that grows fast into
  // a large limit cycle has stopped growing long before the end
  const double w_p = pendulum_frequency(c.vehicle.system.gravity, c.vehicle.system.load.length);
  const auto first =
      std::min(q, static_cast<std::size_t>(std::ceil(2.0 * 2.0 * std::numbers::pi / w_p / T)) + 1);
  const double early = deviation(0, first), third = deviation(2 * q, 3 * q);
  const double late = deviation(3 * q, angles.size());
  if (!(early > 0.0)) return kNaN;
  // a swing decayed to rounding noise (1e-9 of the initial one) has no trend left to read
  if (late < 1e-9 * early) return late / early;
  // grown beyond the initial swing, or still growing from the third quarter to the last
  return third > 0.0 ? std::max(late / early, late / third) : late / early;
}

double simulated_gain_margin(const Config& config, const LoopAnalysisOptions& options, double lo,
                             double hi, double tolerance) {
  auto stable = [&](double k) {
    LoopAnalysisOptions o = options;
    o.gain_scale = options.gain_scale * k;
    return simulated_swing_growth(config, o) < 1.0;
  };
  if (!stable(lo)) return kNaN;
  return crossing(stable, lo, hi, tolerance);
}

TuneResult tune_damping(const Config& config, const TuneOptions& options) {
  TuneResult t;
  const SwingDampingParams& d0 = config.controller.damping;
  // the loop without the feedback: its swing mode is what the shaper meets while the
  // schedule holds the feedback off (the reference moving)
  Config plain = config;
  plain.controller.damping.mode.feedback = false;
  plain.controller.damping.mode.sigmoid = false;
  plain.controller.damping.mode.motion = false;
  const LoopAnalysis open = analyze_loop(plain, {}, false);
  if (!open.model.valid || open.swing_modes.empty()) {
    t.why = open.model.valid ? "no swing mode found in the loop without feedback" : open.model.why;
    return t;
  }
  t.plain_swing = open.swing_modes.front();
  const double T = config.control_period;
  const double period = 2.0 * std::numbers::pi / t.plain_swing.frequency;
  Linearized base;  // the configured loop at its operating point: every candidate starts there
  t.before = analyze_from(config, {}, d0.mode.feedback, nullptr, &base);

  if (d0.mode.feedback) {
    // every (G_d, tau_d) of the grid by the least damping of its swing modes
    struct Candidate {
      double gain, delay, damping;
    };
    std::vector<Candidate> grid;
    Config c = config;
    for (double g : options.gains)
      for (double f : options.delay_fractions) {
        const double tau = std::max(T, std::round(f * period / T) * T);
        c.controller.damping.feedback_gain = g;
        c.controller.damping.feedback_delay = tau;
        const LoopAnalysis a = analyze_from(c, {}, false, &base);
        ++t.evaluated;
        if (!a.model.valid || !a.stable || a.swing_modes.size() < 2) continue;
        grid.push_back({g, tau, a.swing_modes.front().damping_ratio});
      }
    std::sort(grid.begin(), grid.end(),
              [](const Candidate& a, const Candidate& b) { return a.damping > b.damping; });
    // the best that keeps the stated margins: stable at gain_factor x G_d, at
    // delay_factor x tau_d, and on the cable +- cable_tolerance
    for (const Candidate& k : grid) {
      c.controller.damping.feedback_gain = k.gain;
      c.controller.damping.feedback_delay = k.delay;
      auto stable = [&](const Config& x, const LoopAnalysisOptions& o, bool same_cable) {
        const LoopAnalysis a = analyze_from(x, o, false, same_cable ? &base : nullptr);
        ++t.evaluated;
        return a.model.valid && a.stable;
      };
      LoopAnalysisOptions more_gain, more_delay;
      more_gain.gain_scale = options.gain_factor;
      more_delay.extra_delay = (options.delay_factor - 1.0) * k.delay;
      Config shorter = c, longer = c;
      shorter.vehicle.system.load.length *= 1.0 - options.cable_tolerance;
      longer.vehicle.system.load.length *= 1.0 + options.cable_tolerance;
      if (stable(c, more_gain, true) && stable(c, more_delay, true) && stable(shorter, {}, false) &&
          stable(longer, {}, false)) {
        t.feedback_gain = k.gain;
        t.feedback_delay = k.delay;
        t.found = true;
        break;
      }
      ++t.rejected;
    }
    if (!t.found) {
      t.why = "no (G_d, tau_d) of the grid keeps the stated margins";
      return t;
    }
  } else {
    t.found = true;
  }
  Config tuned = config;
  tuned.controller.damping.feedback_gain = t.feedback_gain;
  tuned.controller.damping.feedback_delay = t.feedback_delay;
  t.after = analyze_loop(tuned, {}, d0.mode.feedback);
  // the shaper's frequency and damping: the swing it meets while the reference moves
  const bool feedback_in_motion = d0.mode.feedback && (!d0.mode.sigmoid || d0.mode.motion);
  const SwingMode& m = feedback_in_motion && !t.after.swing_modes.empty()
                           ? t.after.swing_modes.front()
                           : t.plain_swing;
  t.shaper_frequency = m.frequency;
  t.shaper_zeta = std::clamp(m.damping_ratio, 0.0, 0.99);
  t.shaper_from_feedback_loop = feedback_in_motion;
  return t;
}

}  // namespace slung
