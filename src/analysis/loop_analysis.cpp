#include "slung/analysis/loop_analysis.hpp"

#include <Eigen/Eigenvalues>
#include <algorithm>
#include <cmath>
#include <limits>
#include <numbers>

#include "slung/control/angle_rate_filter.hpp"
#include "slung/control/backstepping.hpp"
#include "slung/control/force_to_attitude.hpp"
#include "slung/model/attitude.hpp"
#include "slung/shaping/delayed_feedback.hpp"
#include "slung/shaping/sigmoid_schedule.hpp"
#include "slung/shaping/swing_damping.hpp"
#include "slung/sim/simulator.hpp"

namespace slung {

namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
constexpr double kInf = std::numeric_limits<double>::infinity();

Vec3 rotation_vector(const Eigen::Quaterniond& q_in) {
  Eigen::Quaterniond q = q_in.normalized();
  if (q.w() < 0.0) q.coeffs() = -q.coeffs();
  const double s = q.vec().norm();
  if (s < 1e-12) return 2.0 * q.vec();
  return 2.0 * std::atan2(s, q.w()) / s * q.vec();
}

Eigen::Quaterniond quaternion_of(const Vec3& r) {
  const double a = r.norm();
  const double half = 0.5 * a;
  // sin(a/2)/a without the 0/0 at a = 0
  const double k = a < 1e-8 ? 0.5 - a * a / 48.0 : std::sin(half) / a;
  return Eigen::Quaterniond(std::cos(half), k * r.x(), k * r.y(), k * r.z());
}

// The loop's one-period map x_k -> x_{k+1} in a fixed layout.
class SampledLoop {
 public:
  SampledLoop(const Config& c, const LoopAnalysisOptions& o)
      : c_(c), o_(o), vehicle_(quiet_air(c.vehicle)), rates_(1.0, c.control_period) {
    T_ = c.control_period;
    V_ = o.velocity_N;
    r0_ = c.controller.initial_position_N;
    // the body's attitude as a rotation from level at the set-point's yaw: small about the
    // operating point whatever the yaw (a rotation vector of the attitude itself would wrap
    // near 180 deg)
    q_ref_ = quaternion_zyx(0.0, 0.0, c.controller.yaw);
    attitude_loop_ = c.vehicle.plant == PlantType::kAttitudeLoop;
    motors_ = attitude_loop_ && c.vehicle.attitude_loop.motor_time_constant > 0.0;
    sensors_ = c.sensors.enabled;
    const SwingDampingParams& d = c.controller.damping;
    feedback_ = d.mode.feedback;
    motion_ = d.mode.feedback && d.mode.motion;
    washout_ = d.motion_washout > 0.0 ? d.motion_washout / (d.motion_washout + T_) : 0.0;
    if (sensors_) {
      gnss_delay_ = static_cast<int>(std::max(0.0, std::round(c.sensors.gnss.latency / T_)));
      rates_ = AngleRateFilter(c.sensors.encoders.rate_filter_cutoff, T_);
    }
    if (feedback_) {
      // the generator's own delay (eq. (64) at auto), changed by the extra delay
      const double tau = static_cast<double>(delay_steps_for(effective_feedback_delay(d), T_)) * T_;
      const double steps = std::max(1.0, std::round((tau + o.extra_delay) / T_));
      delay_ = steps * T_;
      gain_ = d.feedback_gain * o.gain_scale;
      const DelayedFeedback probe(gain_, delay_, d.feedback_length, T_, d.feedback_smoothing);
      history_ = static_cast<int>(probe.delay_steps() + probe.half_window());
      // the weight of xi_D in steady flight: the schedule sees |ddr| = 0
      schedule_ = 1.0;
      if (d.mode.sigmoid) {
        SigmoidSchedule s(d.sigmoid, T_);
        s.reset();
        for (std::size_t i = 0; i <= s.window_samples() + 1; ++i) schedule_ = s.update(0.0);
      }
    }
    layout();
  }

  int size() const { return n_; }

  // a state of this layout from another of the same configuration but for the feedback's
  // gain and delay (the blocks before the angle history and the controller's at the end are
  // the same): copied, the angle history filled with the current angles
  Eigen::VectorXd adopt(const Eigen::VectorXd& y) const {
    Eigen::VectorXd x = initial();
    // plant, body, GNSS line and rate filter: the same blocks in every such layout
    const int prefix = motion_ ? i_washout_ : i_history_or_law();
    x.head(prefix) = y.head(prefix);
    if (motion_) {  // dfm's washout input at steady flight: the cable direction itself
      const Vec2 a = y.segment<2>(i_plant_ + 6);
      x.segment<2>(i_washout_) = Vec2(std::sin(a(1)), -std::sin(a(0)));
    }
    // at steady flight df's history holds the angles, dfm's the washed-out oscillation (0)
    for (int j = 0; j < (feedback_ ? history_ : 0); ++j)
      x.segment<2>(i_history_ + 2 * j) = motion_ ? Vec2::Zero() : Vec2(y.segment<2>(i_plant_ + 6));
    x.tail<5>() = y.tail<5>();
    return x;
  }

  const std::vector<std::string>& names() const { return names_; }
  double schedule_gain() const { return feedback_ ? schedule_ : 0.0; }
  double gain() const { return feedback_ ? gain_ : 0.0; }
  double delay() const { return feedback_ ? delay_ : 0.0; }
  bool force_limited() const { return force_limited_; }
  void clear_force_limited() { force_limited_ = false; }

  // the state at rest on the reference: level, holding the weight
  Eigen::VectorXd initial() const {
    Eigen::VectorXd x = Eigen::VectorXd::Zero(n_);
    x.segment<3>(i_plant_ + 3) = V_;
    if (attitude_loop_) {
      x.segment<3>(i_att_).setZero();  // level at the set-point's yaw
      if (motors_) x(i_att_ + 6) = c_.vehicle.system.total_mass() * c_.vehicle.system.gravity;
    }
    for (int j = 0; j < gnss_delay_; ++j) x.segment<3>(i_gnss_ + 6 * j + 3) = V_;
    return x;
  }

  // one control period; returns false if the step leaves finite numbers
  bool step(const Eigen::VectorXd& x, Eigen::VectorXd& out, double feedback_scale = 1.0) {
    out.resize(n_);
    // the plant at t_k (reference at r0)
    const Vec3 p = x.segment<3>(i_plant_) + r0_;
    const Vec3 v = x.segment<3>(i_plant_ + 3);
    const LoadAngles load{x(i_plant_ + 6), x(i_plant_ + 7), x(i_plant_ + 8), x(i_plant_ + 9)};
    const PlantState plant = plant_state_from_angles(p, v, load);
    AttitudeState att;
    if (attitude_loop_) {
      att.q_NB = q_ref_ * quaternion_of(x.segment<3>(i_att_));
      att.omega_B = x.segment<3>(i_att_ + 3);
      if (motors_) {
        att.thrust = x(i_att_ + 6);
        att.torque_B = x.segment<3>(i_att_ + 7);
      }
    }

    // the measurement: the GNSS/INS delay line, encoders through the rate filter
    Vec3 p_m = p, v_m = v;
    Vec2 angles(load.phi, load.theta), rates(load.phi_dot, load.theta_dot);
    if (sensors_) {
      if (gnss_delay_ > 0) {
        const int j = i_gnss_ + 6 * (gnss_delay_ - 1);
        p_m = x.segment<3>(j) + r0_ - V_ * (gnss_delay_ * T_);
        v_m = x.segment<3>(j + 3);
      }
      rates_.reset(x.segment<2>(i_filter_), x.segment<2>(i_filter_ + 2));
      rates_.update(angles);
      rates = rates_.rates();
    }

    // the reference: r0 moving at V, plus S xi_D from the measured angle history (63)-(65)
    ReferenceSample ref;
    ref.r = r0_;
    ref.dr = V_;
    // dfm's input: the oscillating part (the quasi-static direction of a steady leg is that
    // of ddr = 0, straight down) through the washout
    Vec2 o = Vec2::Zero(), w = Vec2::Zero();
    if (motion_) {
      o = Vec2(std::sin(angles(1)), -std::sin(angles(0))) -
          quasi_static_direction(Vec3::Zero(), c_.controller.damping.gravity);
      w = washout_ * (x.segment<2>(i_history_) + o - x.segment<2>(i_washout_));
    }
    if (feedback_ && feedback_scale != 0.0) {
      const SwingDampingParams& d = c_.controller.damping;
      DelayedFeedback df(gain_ * feedback_scale, delay_, d.feedback_length, T_,
                         d.feedback_smoothing);
      const int oldest = i_history_ + 2 * (history_ - 1);
      const ReferenceSample* xi = nullptr;
      if (motion_) {
        df.reset_direction(x.segment<2>(oldest));
        for (int j = history_ - 2; j >= 0; --j)
          df.update_direction(x.segment<2>(i_history_ + 2 * j));
        xi = &df.update_direction(w);
      } else {
        df.reset(x(oldest), x(oldest + 1));
        for (int j = history_ - 2; j >= 0; --j)
          df.update(x(i_history_ + 2 * j), x(i_history_ + 2 * j + 1));
        xi = &df.update(angles(0), angles(1));
      }
      ref.r += schedule_ * xi->r;
      ref.dr += schedule_ * xi->dr;
      ref.ddr += schedule_ * xi->ddr;
    }

    // Theorem 1 from its state, then Appendix A
    BacksteppingController law(c_.controller.model, c_.controller.gains);
    law.reset(x.segment<3>(i_law_), x.segment<2>(i_law_ + 3));
    ControllerInput in;
    in.eta << p_m, angles;
    in.nu << v_m, rates;
    in.reference = ref;
    ControllerOutput u;
    const ControlStatus status = law.update(in, T_, u);
    if (status != ControlStatus::kOk && status != ControlStatus::kForceLimited) return false;
    force_limited_ = force_limited_ || status == ControlStatus::kForceLimited;
    const AttitudeSetpoint sp = force_to_attitude(u.force_N, c_.controller.yaw,
                                                  c_.controller.attitude, c_.controller.mapping);

    // the vehicle over the period, the set-point held
    vehicle_.set_state(plant, att);
    vehicle_.advance(u.force_N, sp, c_.vehicle.substeps);
    const PlantState& next = vehicle_.plant();
    const LoadAngles a = load_angles(next);
    out.segment<3>(i_plant_) = next.p_N - r0_ - V_ * T_;
    out.segment<3>(i_plant_ + 3) = next.v_N;
    out.segment<4>(i_plant_ + 6) << a.phi, a.theta, a.phi_dot, a.theta_dot;
    if (attitude_loop_) {
      const AttitudeState& b = vehicle_.attitude();
      out.segment<3>(i_att_) = rotation_vector(q_ref_.conjugate() * b.q_NB);
      out.segment<3>(i_att_ + 3) = b.omega_B;
      if (motors_) {
        out(i_att_ + 6) = b.thrust;
        out.segment<3>(i_att_ + 7) = b.torque_B;
      }
    }
    // the delay lines move on by one period (positions relative to their own reference)
    if (gnss_delay_ > 0) {
      for (int j = gnss_delay_ - 1; j >= 1; --j)
        out.segment<6>(i_gnss_ + 6 * j) = x.segment<6>(i_gnss_ + 6 * (j - 1));
      out.segment<3>(i_gnss_) = x.segment<3>(i_plant_);
      out.segment<3>(i_gnss_ + 3) = v;
    }
    if (sensors_) {
      out.segment<2>(i_filter_) = angles;
      out.segment<2>(i_filter_ + 2) = rates;
    }
    if (motion_) out.segment<2>(i_washout_) = o;
    if (feedback_) {
      for (int j = history_ - 1; j >= 1; --j)
        out.segment<2>(i_history_ + 2 * j) = x.segment<2>(i_history_ + 2 * (j - 1));
      out.segment<2>(i_history_) = motion_ ? w : angles;
    }
    out.segment<3>(i_law_) = u.wind_estimate_N;
    out.segment<2>(i_law_ + 3) = u.alpha45;
    return out.allFinite();
  }

 private:
  int i_history_or_law() const { return feedback_ ? i_history_ : i_law_; }

  static VehicleConfig quiet_air(VehicleConfig v) {
    v.wind.turbulence.wind_speed_20ft = 0.0;  // gusts are a disturbance, not the loop
    return v;
  }

  void add(const char* name, int count) {
    for (int i = 0; i < count; ++i)
      names_.push_back(count == 1 ? std::string(name)
                                  : std::string(name) + "[" + std::to_string(i) + "]");
    n_ += count;
  }

  void layout() {
    static const char* plant[] = {"p_n", "p_e",   "p_d",     "v_n",    "v_e",
                                  "v_d", "phi_L", "theta_L", "dphi_L", "dtheta_L"};
    i_plant_ = n_;
    for (const char* s : plant) add(s, 1);
    if (attitude_loop_) {
      i_att_ = n_;
      add("attitude_rotvec", 3);
      add("omega_B", 3);
      if (motors_) {
        add("motor_thrust", 1);
        add("motor_torque_B", 3);
      }
    }
    i_gnss_ = n_;
    for (int j = 0; j < gnss_delay_; ++j) {
      add(("gnss_p_k-" + std::to_string(j + 1)).c_str(), 3);
      add(("gnss_v_k-" + std::to_string(j + 1)).c_str(), 3);
    }
    if (sensors_) {
      i_filter_ = n_;
      add("rate_filter_previous", 2);
      add("rate_filter_rates", 2);
    }
    if (motion_) {
      i_washout_ = n_;
      add("washout_previous_input", 2);
    }
    if (feedback_) {
      i_history_ = n_;
      const std::string what = motion_ ? "oscillation_k-" : "angles_k-";
      for (int j = 0; j < history_; ++j) add((what + std::to_string(j + 1)).c_str(), 2);
    }
    i_law_ = n_;
    add("w_hat", 3);
    add("alpha45", 2);
  }

  const Config& c_;
  LoopAnalysisOptions o_;
  VehicleModel vehicle_;
  AngleRateFilter rates_;
  double T_ = 0.02;
  Vec3 V_ = Vec3::Zero(), r0_ = Vec3::Zero();
  Eigen::Quaterniond q_ref_ = Eigen::Quaterniond::Identity();
  bool attitude_loop_ = false, motors_ = false, sensors_ = false, feedback_ = false;
  bool motion_ = false;
  double washout_ = 0.0;
  int i_washout_ = 0;
  bool force_limited_ = false;
  int gnss_delay_ = 0, history_ = 0;
  double delay_ = 0.0, gain_ = 0.0, schedule_ = 0.0;
  int n_ = 0, i_plant_ = 0, i_att_ = 0, i_gnss_ = 0, i_filter_ = 0, i_history_ = 0, i_law_ = 0;
  std::vector<std::string> names_;
};

bool jacobian(SampledLoop& loop, const Eigen::VectorXd& x, double eps, Eigen::MatrixXd& A) {
  const int n = loop.size();
  A.resize(n, n);
  Eigen::VectorXd xp = x, xm = x, fp, fm;
  for (int i = 0; i < n; ++i) {
    const double h = eps * std::max(1.0, std::abs(x(i)));
    xp(i) = x(i) + h;
    xm(i) = x(i) - h;
    if (!loop.step(xp, fp) || !loop.step(xm, fm)) return false;
    A.col(i) = (fp - fm) / (2.0 * h);
    xp(i) = xm(i) = x(i);
  }
  return true;
}

// the steady operating point: settle with the feedback off (the loop the feedback is added
// to), then Newton's method on x = f(x) with it on, which converges also where the loop with
// feedback is unstable
bool operating_point(SampledLoop& loop, const LoopAnalysisOptions& o, Eigen::VectorXd& x,
                     std::string& why, bool settle = true) {
  if (settle) x = loop.initial();
  Eigen::VectorXd next;
  for (int k = 0; settle && k < 6000; ++k) {  // 120 s at 50 Hz
    if (!loop.step(x, next, 0.0)) {
      why = "the loop without the delayed feedback left finite numbers while settling";
      return false;
    }
    const double change = (next - x).lpNorm<Eigen::Infinity>();
    x.swap(next);
    if (change < 1e-11) break;
  }
  Eigen::MatrixXd A;
  for (int it = 0; it < 8; ++it) {
    if (!loop.step(x, next)) {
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
  if (!loop.step(x, next) || (next - x).lpNorm<Eigen::Infinity>() > 1e-8) {
    why = "no steady operating point (Newton's method did not converge)";
    return false;
  }
  return true;
}

// from: a model of the same configuration (but for the feedback's gain and delay) whose
// operating point starts Newton's method, without settling
LoopModel linearize(const Config& config, const LoopAnalysisOptions& o,
                    const LoopModel* from = nullptr) {
  LoopModel m;
  m.period = config.control_period;
  if (config.controller.type != "backstepping") {
    m.why = "the loop analysis models controller.type = backstepping only (this is " +
            config.controller.type + ")";
    return m;
  }
  SampledLoop loop(config, o);
  m.state_names = loop.names();
  m.schedule_gain = loop.schedule_gain();
  m.feedback_gain = loop.gain();
  m.feedback_delay = loop.delay();
  const SensorParams& s = config.sensors;
  const double rate = 1.0 / config.control_period;
  if (s.enabled) {
    m.notes.push_back("sensor noise and encoder quantization are disturbances: left out");
    if (s.gnss.rate > 0.0 && s.gnss.rate < rate - 1e-9)
      m.notes.push_back("GNSS/INS sampled below the control rate: modelled at the control rate");
    if (s.encoders.rate > 0.0 && s.encoders.rate < rate - 1e-9)
      m.notes.push_back("encoders sampled below the control rate: modelled at the control rate");
  }
  if (config.vehicle.wind.turbulence.wind_speed_20ft > 0.0)
    m.notes.push_back("gusts are a disturbance: linearized in the mean wind");
  bool settle = true;
  if (from && from->valid) {
    m.x_star = loop.adopt(from->x_star);
    settle = false;
  }
  if (!operating_point(loop, o, m.x_star, m.why, settle)) return m;
  loop.clear_force_limited();
  if (!jacobian(loop, m.x_star, o.epsilon, m.A)) {
    m.why = "the loop left finite numbers while linearized";
    return m;
  }
  if (loop.force_limited())
    m.notes.push_back("the force is at its limit at the operating point (saturated)");
  m.valid = true;
  return m;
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
                          const LoopModel* from);
}  // namespace

LoopModel linearize_loop(const Config& config, const LoopAnalysisOptions& options) {
  return linearize(config, options);
}

double loop_spectral_radius(const Config& config, const LoopAnalysisOptions& options) {
  const LoopModel m = linearize(config, options);
  return m.valid ? radius_of(m.A) : kNaN;
}

LoopAnalysis analyze_loop(const Config& config, const LoopAnalysisOptions& options, bool margins) {
  return analyze_from(config, options, margins, nullptr);
}

namespace {

LoopAnalysis analyze_from(const Config& config, const LoopAnalysisOptions& options, bool margins,
                          const LoopModel* from) {
  LoopAnalysis r;
  r.model = linearize(config, options, from);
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
      const LoopModel m = linearize(config, o, &r.model);
      return m.valid && radius_of(m.A) < 1.0;
    };
    if (r.stable) {
      r.gain_margin = crossing([&](double k) { return stable_at(k, 0.0); }, 1.0, 16.0, 0.005);
      // delays move in whole periods: search step by step up to one more tau_d
      const double tau = r.model.feedback_delay;
      r.delay_margin = kInf;
      for (double e = T; e <= tau + 1e-9; e += T)
        if (!stable_at(1.0, e)) {
          r.delay_margin = e;
          break;
        }
      r.delay_cut_margin = tau - T;  // stable down to one period unless found otherwise
      for (double e = T; e <= tau - T + 1e-9; e += T)
        if (!stable_at(1.0, -e)) {
          r.delay_cut_margin = e - T;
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
  return r;
}

}  // namespace

Eigen::MatrixXd stability_map(const Config& config, const std::vector<double>& gains,
                              const std::vector<double>& delays,
                              const LoopAnalysisOptions& options) {
  Eigen::MatrixXd out(gains.size(), delays.size());
  for (std::size_t j = 0; j < delays.size(); ++j)
    for (std::size_t i = 0; i < gains.size(); ++i) {
      Config c = config;
      c.controller.damping.feedback_gain = gains[i];
      c.controller.damping.feedback_delay = delays[j];
      LoopAnalysisOptions o = options;
      o.gain_scale = 1.0;
      o.extra_delay = 0.0;
      out(i, j) = loop_spectral_radius(c, o);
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
  if (config.controller.type != "backstepping") {
    t.why =
        "tune models controller.type = backstepping only (this is " + config.controller.type + ")";
    return t;
  }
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
  t.before = analyze_loop(config, {}, d0.mode.feedback);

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
        const LoopAnalysis a = analyze_from(c, {}, false, &open.model);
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
      auto stable = [&](const Config& x, const LoopAnalysisOptions& o) {
        const LoopAnalysis a = analyze_from(x, o, false, &open.model);
        ++t.evaluated;
        return a.model.valid && a.stable;
      };
      LoopAnalysisOptions more_gain, more_delay;
      more_gain.gain_scale = options.gain_factor;
      more_delay.extra_delay = (options.delay_factor - 1.0) * k.delay;
      Config shorter = c, longer = c;
      shorter.vehicle.system.load.length *= 1.0 - options.cable_tolerance;
      longer.vehicle.system.load.length *= 1.0 + options.cable_tolerance;
      if (stable(c, more_gain) && stable(c, more_delay) && stable(shorter, {}) &&
          stable(longer, {})) {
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
