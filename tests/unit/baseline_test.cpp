// The baseline controllers of docs/benchmarks.md, each on its own law: the hover
// linearization against the analytic small-angle model, the Riccati solver against the
// scalar closed form (tests/validation/test_lqr.py checks it against SciPy), the cascade's
// step response against the continuous-time closed loop, ArduPilot's slung-payload law's
// offsets against the script's arithmetic, and the geometric controller's equilibrium and
// exponential convergence.

#include <gtest/gtest.h>

#include <Eigen/Eigenvalues>
#include <cmath>
#include <limits>
#include <unsupported/Eigen/MatrixFunctions>

#include "slung/analysis/metrics.hpp"
#include "slung/analysis/run_loop.hpp"
#include "slung/control/ardupilot_slung.hpp"
#include "slung/control/cascade_pid.hpp"
#include "slung/control/controllers.hpp"
#include "slung/control/geometric.hpp"
#include "slung/control/lqr.hpp"
#include "slung/core/math.hpp"
#include "slung/core/riccati.hpp"
#include "slung/model/linearization.hpp"
#include "slung/model/plant.hpp"
#include "slung/sim/simulator.hpp"

namespace slung {
namespace {

ControllerInput hover_input(const Vec3& p = Vec3(0, 0, -10)) {
  ControllerInput in;
  in.eta << p, 0.0, 0.0;
  in.reference.r = p;
  in.payload_p_N = p + Vec3(0, 0, 4.2);
  return in;
}

// ---- the hover linearization ----------------------------------------------------------

TEST(HoverLinearization, MatchesTheAnalyticSmallAngleModel) {
  SlungParams p;
  p.load.damping = 0.0;
  const HoverLinearization lin = hover_linearization(p);
  const double mc = p.vehicle.mass, ml = p.load.mass, L = p.load.length, g = p.gravity;
  const double M = mc + ml;
  Eigen::Matrix<double, 10, 10> A = Eigen::Matrix<double, 10, 10>::Zero();
  Eigen::Matrix<double, 10, 3> B = Eigen::Matrix<double, 10, 3>::Zero();
  A.topRightCorner<5, 5>().setIdentity();
  // x and theta_L: m_c x'' = F_x + m_L g theta,  m_c L theta'' = -M g theta - F_x
  A(5, 4) = ml * g / mc;
  A(9, 4) = -M * g / (mc * L);
  B(5, 0) = 1.0 / mc;
  B(9, 0) = -1.0 / (mc * L);
  // y and phi_L (n_y = -phi): m_c y'' = F_y - m_L g phi,  m_c L phi'' = -M g phi + F_y
  A(6, 3) = -ml * g / mc;
  A(8, 3) = -M * g / (mc * L);
  B(6, 1) = 1.0 / mc;
  B(8, 1) = 1.0 / (mc * L);
  B(7, 2) = 1.0 / M;
  // central differences with h = 1e-6: truncation ~h^2, round-off ~1e-16 * |f| / h ~ 1e-9
  EXPECT_LT((lin.A - A).cwiseAbs().maxCoeff(), 1e-7);
  EXPECT_LT((lin.B - B).cwiseAbs().maxCoeff(), 1e-7);
}

TEST(HoverLinearization, ZeroOrderHoldOfADoubleIntegrator) {
  Eigen::MatrixXd A(2, 2), B(2, 1), Ad, Bd;
  A << 0, 1, 0, 0;
  B << 0, 1;
  zoh_discretize(A, B, 0.1, Ad, Bd);
  EXPECT_NEAR(Ad(0, 1), 0.1, 1e-14);
  EXPECT_NEAR(Bd(0, 0), 0.005, 1e-14);  // T^2 / 2
  EXPECT_NEAR(Bd(1, 0), 0.1, 1e-14);
}

// ---- the Riccati solver ----------------------------------------------------------------

TEST(Riccati, ScalarClosedForm) {
  // P = a^2 P - a^2 b^2 P^2 / (r + b^2 P) + q  <=>  b^2 P^2 + (r - a^2 r - q b^2) P - q r = 0
  for (double a : {0.5, 1.0, 1.3}) {
    const double b = 0.7, q = 2.0, r = 0.3;
    Eigen::MatrixXd A(1, 1), B(1, 1), Q(1, 1), R(1, 1);
    A << a;
    B << b;
    Q << q;
    R << r;
    const RiccatiSolution s = solve_dare(A, B, Q, R);
    const double c = r - a * a * r - q * b * b;
    const double P = (-c + std::sqrt(c * c + 4 * b * b * q * r)) / (2 * b * b);
    ASSERT_TRUE(s.converged) << a;
    EXPECT_NEAR(s.P(0, 0), P, 1e-12 * P) << a;
    EXPECT_NEAR(s.K(0, 0), a * b * P / (r + b * b * P), 1e-12) << a;
  }
}

TEST(Lqr, DesignOnTheSlungModelIsStabilizingAndSatisfiesTheRiccatiEquation) {
  const SlungParams p;
  const LqrDesign d = design_lqr(p, LqrWeights{}, 0.02);
  ASSERT_TRUE(d.converged);
  EXPECT_LT(d.spectral_radius, 1.0);
  const Eigen::MatrixXd S = d.R + d.Bd.transpose() * d.P * d.Bd;
  const Eigen::MatrixXd rhs =
      d.Ad.transpose() * d.P * d.Ad -
      d.Ad.transpose() * d.P * d.Bd * S.ldlt().solve(d.Bd.transpose() * d.P * d.Ad) + d.Q;
  EXPECT_LT((d.P - rhs).cwiseAbs().maxCoeff() / d.P.cwiseAbs().maxCoeff(), 1e-10);
  // symmetric about x and y: the x gain on x equals the y gain on y
  EXPECT_NEAR(d.K(0, 0), d.K(1, 1), 1e-9 * std::abs(d.K(0, 0)));
}

TEST(Lqr, HoldsHoverAndRemovesAConstantWindWithItsIntegral) {
  Scenario s;
  s.controller_type = "lqr";
  s.route.waypoints = {s.initial.position_N};
  s.wind_N = Vec3(2.0, -1.0, 0.0);
  s.simulation.duration = 120.0;
  Simulator sim(s);
  const RunMetrics m = run(sim.config());
  EXPECT_EQ(m.status, RunStatus::kCompleted);
  // the integral converges to the wind: w_hat -> w (Q's integral weight sets the rate)
  EXPECT_LT(m.wind_estimate_error_N, 0.02);
  EXPECT_LT(m.final_position_error_m, 0.01);
}

// ---- the cascade ----------------------------------------------------------------------

// the cascade flying a point mass (no load) exactly (constant acceleration over each step)
// toward in.reference for n steps of dt; each(k, x, v, a) sees every step
template <typename Each>
void fly_point_mass(CascadePidLaw& law, const SlungParams& model, ControllerInput in, double dt,
                    int n, Each&& each) {
  Vec3 x = Vec3::Zero(), v = Vec3::Zero();
  for (int k = 1; k <= n; ++k) {
    in.eta.head<3>() = x;
    in.nu.head<3>() = v;
    ControllerOutput out;
    ASSERT_EQ(law.step(in, dt, out), ControlStatus::kOk);
    const Vec3 a = out.force_N / model.total_mass() + model.gravity * Vec3::UnitZ();
    x += v * dt + 0.5 * a * dt * dt;
    v += a * dt;
    each(k, x, v, a);
  }
}

TEST(CascadePid, SmallStepFollowsTheContinuousClosedLoop) {
  // a point mass (no load) under the cascade without D and limits: the continuous closed
  // loop x'' = Kv (Kp (r - x) - x') + I, I' = Ki (Kp (r - x) - x'). At dt = 1 ms the
  // sampled loop differs from it by O(dt) (forward-Euler integral, zero-order hold).
  SlungParams model;
  model.load.mass = 0.0;
  CascadeGains g;
  g.vel_d_xy = 0.0;
  CascadePidLaw law(model, g);
  ControllerInput in = hover_input(Vec3::Zero());
  law.start(in);
  const double dt = 1e-3, step = 0.5;
  in.reference.r = Vec3(step, 0, 0);
  Eigen::Matrix3d Acl;
  Acl << 0, 1, 0, -g.vel_p_xy * g.pos_p_xy, -g.vel_p_xy, 1, -g.vel_i_xy * g.pos_p_xy, -g.vel_i_xy,
      0;
  double max_gap = 0.0;
  Vec3 x_end = Vec3::Zero();
  fly_point_mass(law, model, in, dt, 20000, [&](int k, const Vec3& x, const Vec3&, const Vec3&) {
    // the continuous response to the error e = x - r from e(0) = -step
    const Eigen::Vector3d z = (Acl * (k * dt)).exp() * Eigen::Vector3d(-step, 0, 0);
    max_gap = std::max(max_gap, std::abs((x.x() - step) - z(0)));
    x_end = x;
  });
  EXPECT_LT(max_gap, 0.01 * step);
  EXPECT_NEAR(x_end.x(), step, 1e-3);
  EXPECT_NEAR(x_end.z(), 0.0, 1e-9);
}

TEST(CascadePid, RespectsItsSpeedAndAccelerationLimitsOnALongStep) {
  // a 100 m position step (no reference shaping): the speed target is held at speed_max,
  // so the velocity loop sees a step; without D its closed loop (Kv s + Ki) / (s^2 + Kv s +
  // Ki) = (2 s + 1) / (s + 1)^2 at the defaults peaks at 1 + e^-2 (t = 2 s)
  SlungParams model;
  model.load.mass = 0.0;
  CascadeGains g;
  g.speed_max_xy = 2.0;
  g.vel_d_xy = 0.0;
  CascadePidLaw law(model, g);
  ControllerInput in = hover_input(Vec3::Zero());
  law.start(in);
  in.reference.r = Vec3(100.0, 0, 0);
  double vmax = 0.0, amax = 0.0;
  Vec3 x_end = Vec3::Zero();
  fly_point_mass(law, model, in, 0.01, 10000,
                 [&](int, const Vec3& x, const Vec3& v, const Vec3& a) {
                   vmax = std::max(vmax, v.norm());
                   amax = std::max(amax, a.norm());
                   x_end = x;
                 });
  EXPECT_LE(amax, g.accel_max_xy + 1e-9);
  // sampled at 100 Hz: within 1 % of the continuous peak
  EXPECT_NEAR(vmax, (1.0 + std::exp(-2.0)) * g.speed_max_xy, 0.01 * g.speed_max_xy);
  EXPECT_NEAR(x_end.x(), 100.0, 1e-2);
}

TEST(CascadePid, DerivativeIsTheLowPassedRateOfTheVelocityError) {
  // at the reference (p = r, dr = 0) with the velocity falling as v = -s t and no
  // integral, the error e = s t rises at s: the acceleration is Kv s t_k + Kd d_k with
  // d_k = s (1 - (1 - a)^(k - 1)), a = 1 - exp(-2 pi f_c dt), the exact first-order low-pass
  // of the constant rate s (the first step has no previous error: d_1 = 0)
  SlungParams model;
  model.load.mass = 0.0;
  CascadeGains g;
  g.vel_i_xy = 0.0;
  CascadePid pid(model, g);
  const double dt = 0.02, slope = 0.7;
  const double a = 1.0 - std::exp(-2.0 * M_PI * g.d_filter_hz * dt);
  for (int k = 1; k <= 50; ++k) {
    const double t = k * dt;
    Vec3 f;
    ASSERT_TRUE(pid.update(Vec3::Zero(), Vec3(-slope * t, 0, 0), Vec3::Zero(), Vec3::Zero(),
                           Vec3::Zero(), dt, f));
    const double d = slope * (1.0 - std::pow(1.0 - a, k - 1));
    const double expected = g.vel_p_xy * slope * t + g.vel_d_xy * d;
    EXPECT_NEAR(f.x() / model.total_mass(), expected, 1e-12) << k;
  }
}

TEST(CascadePid, IntegralCancelsAConstantWind) {
  Scenario s;
  s.controller_type = "pid";
  s.route.waypoints = {s.initial.position_N};
  s.wind_N = Vec3(1.5, 1.0, 0.0);
  s.simulation.duration = 90.0;
  const RunMetrics m = run(resolve(s));
  EXPECT_LT(m.final_position_error_m, 0.01);
  EXPECT_LT(m.wind_estimate_error_N, 0.05);
}

// ---- ArduPilot's slung-payload law ----------------------------------------------------

TEST(ArduPilotSlung, MovesTowardTheSwungPayloadWithGainVelP) {
  // a payload swinging north and decelerating back toward the vertical (a_x < 0): the
  // velocity offset is -VEL_P a, i.e. toward the payload (the script's sign)
  const SlungParams model;
  ArduPilotSlungParams ap;
  ap.wp_pos_p = 0.0;
  ArduPilotSlungLaw law(model, CascadeGains{}, ap);
  ControllerInput in = hover_input();
  in.payload_p_N = in.eta.head<3>() + Vec3(0.5, 0, 4.17);
  law.start(in);
  ControllerOutput out;
  const double dt = 0.02;
  for (int k = 0; k <= 10; ++k) {  // 0.2 s: two payload samples at 10 Hz
    in.t = k * dt;
    in.payload_v_N = Vec3(-0.3 * in.t, 0, 0);  // a_x = -0.3 m/s^2
    ASSERT_EQ(law.step(in, dt, out), ControlStatus::kOk);
  }
  EXPECT_NEAR(law.payload_acceleration().x(), -0.3, 1e-9);
  EXPECT_NEAR(law.velocity_offset().x(), 0.5 * 0.3, 1e-9);
  EXPECT_EQ(law.velocity_offset().z(), 0.0);
}

TEST(ArduPilotSlung, RestingOffsetIsTheScriptsLowPassAtThePayloadRate) {
  // the payload steps 0.4 m east after the first sample; each 10 Hz sample then moves the
  // resting offset by alpha = h / (h + TC / 2 pi) of the rest of the way
  const SlungParams model;
  const ArduPilotSlungParams ap;
  ArduPilotSlungLaw law(model, CascadeGains{}, ap);
  ControllerInput in = hover_input();
  in.payload_p_N = in.eta.head<3>() + Vec3(0, 0, 4.2);
  law.start(in);
  ControllerOutput out;
  const double alpha = 0.1 / (0.1 + ap.rest_offset_tc / (2.0 * M_PI));
  for (int k = 0; k <= 100; ++k) {  // 2 s at 50 Hz: samples at k = 0, 5, 10, ...
    in.t = k * 0.02;
    if (k > 0) in.payload_p_N = in.eta.head<3>() + Vec3(0, 0.4, 4.18);
    ASSERT_EQ(law.step(in, 0.02, out), ControlStatus::kOk);
    if (k % 5 == 0 && k > 0) {
      const int samples = k / 5;
      EXPECT_NEAR(law.resting_offset().y(), 0.4 * (1.0 - std::pow(1.0 - alpha, samples)), 1e-9)
          << k;
      EXPECT_TRUE(law.resting_offset_valid());
    }
  }
}

TEST(ArduPilotSlung, BeyondDistMaxItSendsNothingAndTheOffsetTimesOut) {
  // in range and swinging: the offset moves; then the payload is beyond dist_max: the last
  // velocity target is held (AC_PosControl integrates it) and dropped after 3 s
  const SlungParams model;
  ArduPilotSlungParams ap;
  ap.dist_max = 0.3;
  ap.wp_pos_p = 0.0;
  ArduPilotSlungLaw law(model, CascadeGains{}, ap);
  ControllerInput in = hover_input();
  in.payload_p_N = in.eta.head<3>() + Vec3(0.2, 0, 4.19);
  law.start(in);
  ControllerOutput out;
  int k = 0;
  for (; k <= 20; ++k) {  // 0.4 s in range, a_x = -0.3
    in.t = k * 0.02;
    in.payload_v_N = Vec3(-0.3 * in.t, 0, 0);
    ASSERT_EQ(law.step(in, 0.02, out), ControlStatus::kOk);
  }
  const Vec3 held = law.velocity_offset();
  EXPECT_NEAR(held.x(), 0.5 * 0.3, 1e-9);
  in.payload_p_N = in.eta.head<3>() + Vec3(0.4, 0, 4.18);  // out of range from here
  for (; k <= 20 + 140; ++k) {                             // 2.8 s: held, whatever the payload does
    in.t = k * 0.02;
    in.payload_v_N = Vec3(0.9 * in.t, 0, 0);
    ASSERT_EQ(law.step(in, 0.02, out), ControlStatus::kOk);
    ASSERT_EQ(law.velocity_offset(), held) << k;
  }
  for (; k <= 20 + 200; ++k) {  // past 3 s since the last send: dropped
    in.t = k * 0.02;
    ASSERT_EQ(law.step(in, 0.02, out), ControlStatus::kOk);
  }
  EXPECT_EQ(law.velocity_offset().norm(), 0.0);
  EXPECT_EQ(law.position_offset().norm(), 0.0);
  // and the offset the vehicle flies is shaped back to zero (time constant 2 / k = 1 s)
  EXPECT_GT(law.flown_offset().norm(), 0.05);
  for (; k <= 20 + 200 + 500; ++k) {  // 10 s more
    in.t = k * 0.02;
    ASSERT_EQ(law.step(in, 0.02, out), ControlStatus::kOk);
  }
  EXPECT_LT(law.flown_offset().norm(), 1e-3);
}

TEST(ArduPilotSlung, ReturnsSoThatTheRestingPayloadIsOverTheWaypoint) {
  // a payload hanging still 0.4 m east (drag): the offset settles at -0.4 m, time constant
  // 1 / WP_POS_P = 20 s (after the resting filter, TC / 2 pi = 1.6 s)
  const SlungParams model;
  const ArduPilotSlungParams ap;
  ArduPilotSlungLaw law(model, CascadeGains{}, ap);
  ControllerInput in = hover_input();
  in.payload_p_N = in.eta.head<3>() + Vec3(0, 0.4, 4.18);
  law.start(in);
  ControllerOutput out;
  for (int k = 0; k <= 15000; ++k) {  // 300 s
    in.t = k * 0.02;
    ASSERT_EQ(law.step(in, 0.02, out), ControlStatus::kOk);
  }
  EXPECT_NEAR(law.position_offset().y(), -0.4, 1e-3);
  EXPECT_NEAR(law.position_offset().x(), 0.0, 1e-9);
  // beyond dist_max nothing new is commanded: the offset targets are held
  ArduPilotSlungParams near = ap;
  near.dist_max = 0.3;
  ArduPilotSlungLaw far(model, CascadeGains{}, near);
  far.start(in);
  for (int k = 0; k <= 500; ++k) {
    in.t = k * 0.02;
    ASSERT_EQ(far.step(in, 0.02, out), ControlStatus::kOk);
  }
  EXPECT_EQ(far.position_offset().norm(), 0.0);
}

TEST(ArduPilotSlung, DampsTheSwingOfTheIdealStepThatPidLeaves) {
  Scenario s;
  s.controller_type = "pid";
  const RunMetrics pid = run(resolve(s));
  s.controller_type = "ardupilot_slung";
  const RunMetrics ap = run(resolve(s));
  ASSERT_EQ(ap.status, RunStatus::kCompleted);
  EXPECT_LT(ap.swing_residual_rms_deg, 0.1 * pid.swing_residual_rms_deg);
}

// ---- the geometric controller ---------------------------------------------------------

TEST(Geometric, HoverIsAnEquilibrium) {
  const SlungParams model;
  GeometricLaw law(model, GeometricGains{});
  ControllerInput in = hover_input();
  law.start(in);
  ControllerOutput out;
  ASSERT_EQ(law.step(in, 0.02, out), ControlStatus::kOk);
  EXPECT_LT((out.force_N - Vec3(0, 0, -model.total_mass() * model.gravity)).norm(), 1e-12);
  EXPECT_LT((law.cable_command() - Vec3::UnitZ()).norm(), 1e-15);
}

TEST(Geometric, LoadPositionAndCableConvergeExponentially) {
  // from a 20 deg swing and 1 m off, ideal force actuation, no wind: the errors of the
  // load's position and of the cable direction decay exponentially (Sreenath et al.,
  // Prop. 1); their envelope over successive 10 s windows shrinks by a steady factor
  Scenario s;
  s.controller_type = "geometric";
  s.controller_params.get<GeometricGains>("geometric").integral_rate = 0.0;  // the paper's law
  s.route.waypoints = {Vec3(1.0, 0.0, -10.0)};
  s.initial.load.theta = 20.0 * kDegToRad;
  s.simulation.duration = 40.0;
  const Config c = resolve(s);
  double env[4] = {0, 0, 0, 0};
  const RunMetrics m = run(c, [&](const StepRecord& r) {
    const Vec3 load = r.plant.p_N + c.vehicle.system.load.length * r.plant.n_N;
    const double e =
        (load - Vec3(1.0, 0.0, -10.0 + 4.2)).norm() + (r.plant.n_N - Vec3::UnitZ()).norm();
    const int w = std::min(3, static_cast<int>(r.t / 10.0));
    env[w] = std::max(env[w], e);
  });
  ASSERT_EQ(m.status, RunStatus::kCompleted);
  EXPECT_LT(env[3], 1e-3);
  EXPECT_LT(env[2] / env[1], 0.2);
  EXPECT_LT(env[3] / env[2], 0.2);
}

TEST(Geometric, TracksTheLoadAlongAMovingReference) {
  // the differentially flat feed-forward: along a four-waypoint route (ideal force) the load
  // follows its reference (hanging under the UAV's) to 1.5 mm mean, 7 mm max. Without F_ff
  // the mean is 41 mm, without the flat rates of n_d too 165 mm (measured by removing
  // them): the bound of 5 mm keeps a 3x margin and fails either omission
  Scenario s;
  s.controller_type = "geometric";
  s.route.waypoints = {Vec3(10, 10, -10), Vec3(20, 0, -10), Vec3(10, -10, -10), Vec3(0, 0, -10)};
  const RunMetrics m = run(resolve(s));
  ASSERT_EQ(m.status, RunStatus::kCompleted);
  EXPECT_LT(m.load_error_mean_m, 0.005);
  EXPECT_LT(m.load_error_max_m, 0.03);
}

// ---- every baseline -------------------------------------------------------------------

TEST(Baselines, RefuseBadInputAndHoldTheirLastForce) {
  const SlungParams model;
  const double nan = std::numeric_limits<double>::quiet_NaN();
  FlightControllerConfig fc;
  for (const char* t : {"pid", "ardupilot_slung", "geometric", "lqr"}) {
    fc.type = t;
    auto law = make_controller(fc);
    ControllerInput in = hover_input();
    law->start(in);
    ControllerOutput out;
    ASSERT_EQ(law->step(in, 0.02, out), ControlStatus::kOk) << t;
    const Vec3 held = out.force_N;
    ControllerInput bad = in;
    bad.nu(3) = nan;
    EXPECT_EQ(law->step(bad, 0.02, out), ControlStatus::kInvalidInput) << t;
    EXPECT_EQ(out.force_N, held);
    EXPECT_EQ(law->step(in, 0.0, out), ControlStatus::kInvalidTimeStep) << t;
    EXPECT_EQ(law->step(in, nan, out), ControlStatus::kInvalidTimeStep) << t;
    EXPECT_TRUE(out.force_N.allFinite());
    EXPECT_STREQ(law->name(), t);
  }
}

TEST(Baselines, NamesRoundTrip) {
  // every registered name builds a controller of that name
  for (const auto& n : controller_type_names()) {
    ASSERT_TRUE(is_controller(n)) << n;
    FlightControllerConfig fc;
    fc.type = n;
    EXPECT_STREQ(make_controller(fc)->name(), n.c_str());
  }
  EXPECT_FALSE(is_controller("PID"));
  EXPECT_FALSE(is_feedback_controller("open_loop"));
  EXPECT_TRUE(is_feedback_controller("lqr"));
}

}  // namespace
}  // namespace slung
