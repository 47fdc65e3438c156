// The backstepping controller of Theorem 1: the law against the vector form (31), and
// robustness of the real-time path (finite outputs, statuses).

#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <random>

#include "slung/control/backstepping.hpp"
#include "slung/model/kane.hpp"

namespace slung {
namespace {

ControllerInput random_input(std::mt19937& rng) {
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  ControllerInput in;
  in.eta << 5 * u(rng), 5 * u(rng), -10 + 2 * u(rng), 0.8 * u(rng), 0.8 * u(rng);
  in.nu << 2 * u(rng), 2 * u(rng), u(rng), u(rng), u(rng);
  in.reference.r << 5 * u(rng), 5 * u(rng), -10 + 2 * u(rng);
  in.reference.dr << 2 * u(rng), 2 * u(rng), 0.5 * u(rng);
  in.reference.ddr << u(rng), u(rng), 0.2 * u(rng);
  return in;
}

TEST(Controller, ForceIsRowsOneToThreeOfTheVectorLaw31AndRowsFourFiveVanish) {
  // tau = C alpha + G + D alpha - H^T z1 + M alpha' - K2 z2 - H^T w_hat  (31), general K1, K2.
  // With dt = 1e-7 the backward-Euler alpha_4:5 step equals (42) to O(dt), so rows 4:5 of
  // (31) vanish to ~1e-6 and rows 1:3 equal F to the same order.
  std::mt19937 rng(11);
  SlungParams model;
  BacksteppingGains gains;
  gains.K1 << 1.2, 0.1, 0.0, 0.1, 0.9, 0.05, 0.0, 0.05, 1.1;
  gains.K2 = (Vec5() << 5, 4, 6, 1.5, 0.8).finished().asDiagonal();
  gains.K2(0, 3) = gains.K2(3, 0) = 0.3;
  for (int i = 0; i < 200; ++i) {
    BacksteppingController ctrl(model, gains);
    const Vec2 alpha45(0.3 * i / 200.0, -0.2);
    const Vec3 w_hat(0.5, -0.2, 0.1);
    ctrl.reset(w_hat, alpha45);
    const ControllerInput in = random_input(rng);
    const double dt = 1e-7;
    ControllerOutput out;
    ASSERT_EQ(ctrl.update(in, dt, out), ControlStatus::kOk);

    const Vec3 z1 = in.eta.head<3>() - in.reference.r;
    Vec5 alpha;
    alpha << in.reference.dr - gains.K1 * z1, alpha45;
    const Vec5 z2 = in.nu - alpha;
    Vec5 alpha_dot;
    alpha_dot << in.reference.ddr - gains.K1 * (in.nu.head<3>() - in.reference.dr),
        (out.alpha45 - alpha45) / dt;
    const Mat5 M = mass_matrix(in.eta, model, gains.epsilon);
    const Mat5 C = coriolis_matrix(in.eta, in.nu, model, gains.epsilon);
    Eigen::Matrix<double, 3, 5> H = Eigen::Matrix<double, 3, 5>::Zero();
    H.leftCols<3>().setIdentity();
    const Vec5 tau = C * alpha + gravity_vector(in.eta, model) + damping_matrix(model) * alpha -
                     H.transpose() * z1 + M * alpha_dot - gains.K2 * z2 - H.transpose() * w_hat;
    EXPECT_LT((tau.head<3>() - out.force_N).norm(), 1e-5);
    EXPECT_LT(tau.tail<2>().norm(), 1e-5);
    EXPECT_LT((out.wind_estimate_N - (w_hat + dt * gains.rho * z2.head<3>())).norm(), 1e-15);
  }
}

TEST(Controller, HoverAtRestNeedsTheTotalWeight) {
  SlungParams model;
  BacksteppingController ctrl(model, BacksteppingGains{});
  ControllerInput in;
  in.eta << 1, 2, -3, 0, 0;
  in.reference.r = Vec3(1, 2, -3);
  ControllerOutput out;
  ctrl.update(in, 0.02, out);
  EXPECT_LT((out.force_N - Vec3(0, 0, -model.total_mass() * model.gravity)).norm(), 1e-12);
}

TEST(Controller, OutputsStayFiniteOverRandomAndExtremeStates) {
  // 10^5 steps: ordinary states, theta_L within 1e-6 of +-pi/2, huge errors and rates
  std::mt19937 rng(12);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  SlungParams model;
  BacksteppingController ctrl(model, BacksteppingGains{});
  int held = 0;
  for (int i = 0; i < 100000; ++i) {
    ControllerInput in = random_input(rng);
    switch (i % 5) {
      case 1:
        in.eta(4) = (i % 2 ? 1 : -1) * (M_PI / 2 - 1e-6 * std::abs(u(rng)));
        break;
      case 2:
        in.eta.head<3>() *= std::pow(10.0, 6 + 302 * std::abs(u(rng)));
        break;
      case 3:
        in.nu *= std::pow(10.0, 3 + 150 * std::abs(u(rng)));
        break;
      case 4:
        in.eta(4) = M_PI / 2;
        in.nu(3) = 50 * u(rng);
        in.nu(4) = 50 * u(rng);
        break;
      default:
        break;
    }
    if (i % 1000 == 0) ctrl.reset();
    ControllerOutput out;
    const ControlStatus st = ctrl.update(in, 0.02, out);
    ASSERT_TRUE(out.force_N.allFinite()) << i;
    ASSERT_TRUE(out.wind_estimate_N.allFinite()) << i;
    ASSERT_TRUE(out.alpha45.allFinite()) << i;
    ASSERT_TRUE(ctrl.wind_estimate().allFinite() && ctrl.alpha45().allFinite());
    if (st != ControlStatus::kOk) ++held;
  }
  // huge errors overflow the law (|z1| up to 1e306): those are held, not propagated
  EXPECT_GT(held, 0);
}

TEST(Controller, RejectsBadInputWithAStatus) {
  SlungParams model;
  BacksteppingController ctrl(model, BacksteppingGains{});
  ControllerInput in;
  ControllerOutput out;
  ASSERT_EQ(ctrl.update(in, 0.02, out), ControlStatus::kOk);
  const Vec3 good = out.force_N;
  const double nan = std::numeric_limits<double>::quiet_NaN();
  for (double dt : {0.0, -0.01, nan, std::numeric_limits<double>::infinity(), 5.0}) {
    EXPECT_EQ(ctrl.update(in, dt, out), ControlStatus::kInvalidTimeStep);
    EXPECT_EQ(out.force_N, good);
  }
  in.eta(3) = nan;
  EXPECT_EQ(ctrl.update(in, 0.02, out), ControlStatus::kInvalidInput);
  EXPECT_EQ(out.force_N, good);
  in.eta(3) = 0.0;
  in.reference.ddr(1) = std::numeric_limits<double>::infinity();
  EXPECT_EQ(ctrl.update(in, 0.02, out), ControlStatus::kInvalidInput);
  EXPECT_TRUE(ctrl.wind_estimate().isZero());
}

TEST(Controller, ForceLimitScalesTheForce) {
  SlungParams model;
  BacksteppingGains gains;
  gains.force_limit = 30.0;
  BacksteppingController ctrl(model, gains);
  ControllerInput in;
  in.reference.r = Vec3(100, 0, 0);
  ControllerOutput out;
  EXPECT_EQ(ctrl.update(in, 0.02, out), ControlStatus::kForceLimited);
  EXPECT_NEAR(out.force_N.norm(), 30.0, 1e-12);
}

}  // namespace
}  // namespace slung
