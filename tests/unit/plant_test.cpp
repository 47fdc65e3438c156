// The unit-vector plant: energy, agreement with eq. (12), 4th-order convergence, and
// regularity where eq. (12) is singular.

#include "slung/model/plant.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <sstream>

#include "slung/model/kane.hpp"

namespace slung {
namespace {

PlantState swinging(double phi, double theta, double dphi, double dtheta) {
  return plant_state_from_angles(Vec3(1, 2, -10), Vec3(0.5, -0.3, 0.1),
                                 LoadAngles{phi, theta, dphi, dtheta});
}

TEST(Plant, AnglesRoundTrip) {
  for (double phi : {-1.2, -0.3, 0.0, 0.7, 1.3})
    for (double theta : {-1.4, -0.2, 0.0, 0.5, 1.4}) {
      const PlantState s = swinging(phi, theta, 0.4, -0.7);
      const LoadAngles a = load_angles(s);
      EXPECT_NEAR(a.phi, phi, 1e-12);
      EXPECT_NEAR(a.theta, theta, 1e-12);
      EXPECT_NEAR(a.phi_dot, 0.4, 1e-9);
      EXPECT_NEAR(a.theta_dot, -0.7, 1e-9);
      EXPECT_NEAR(s.n_N.norm(), 1.0, 1e-15);
      EXPECT_NEAR(s.n_N.dot(s.n_dot_N), 0.0, 1e-15);
    }
  // sign conventions (docs/model.md, choice 1): theta > 0 swings the load north, phi > 0 west
  EXPECT_GT(cable_direction(0.0, 0.3).x(), 0.0);
  EXPECT_LT(cable_direction(0.3, 0.0).y(), 0.0);
}

TEST(Plant, EnergyIsConservedWithoutDampingOrInput) {
  // d = 0, F = w = 0 (the pair falls freely while the load swings about the UAV), and
  // F = hover force (E - F.p is then the invariant). 60 s at the default 1 kHz step.
  // Measured drift: hover 5e-13 J; free fall 4e-9 J, which is round-off on the 4.8e5 J of
  // kinetic energy after a 17 km fall (1e-14 relative). Bound: 1e-10 J + 1e-13 |E_kin|.
  SlungParams p;
  p.load.damping = 0.0;
  for (const Vec3& F : {Vec3(0, 0, 0), Vec3(0, 0, -p.total_mass() * p.gravity)}) {
    PlantState s = swinging(0.4, -0.6, 0.5, 0.3);
    const PlantInput u{F, Vec3::Zero()};
    auto invariant = [&](const PlantState& x) { return total_energy(x, p) - u.force_N.dot(x.p_N); };
    const double e0 = invariant(s);
    double worst = 0.0;
    for (int i = 0; i < 60000; ++i) {
      plant_rk4_step(s, u, p, 1e-3);
      const double kinetic =
          total_energy(s, p) + p.total_mass() * p.gravity * s.p_N.z();  // approx. E_kin
      const double drift = std::abs(invariant(s) - e0);
      ASSERT_LT(drift, 1e-10 + 1e-13 * std::abs(kinetic)) << "F_z = " << F.z() << ", step " << i;
      worst = std::max(worst, drift);
    }
    std::ostringstream text;
    text << std::scientific << worst;
    RecordProperty(F.isZero() ? "drift_free_fall_J" : "drift_hover_J", text.str());
  }
}

TEST(Plant, DampingDissipates) {
  SlungParams p;
  p.load.damping = 0.2;
  for (auto model : {SwingDampingModel::kAngles, SwingDampingModel::kIsotropic}) {
    p.load.damping_model = model;
    PlantState s = swinging(0.4, -0.6, 0.5, 0.3);
    const PlantInput u{Vec3(0, 0, -p.total_mass() * p.gravity), Vec3::Zero()};
    auto invariant = [&](const PlantState& x) { return total_energy(x, p) - u.force_N.dot(x.p_N); };
    double prev = invariant(s);
    for (int i = 0; i < 5000; ++i) {
      plant_rk4_step(s, u, p, 1e-3);
      const double e = invariant(s);
      EXPECT_LE(e, prev + 1e-9);
      prev = e;
    }
  }
}

Vec5 eta_of(const PlantState& s) {
  Vec5 eta, nu;
  generalized_coordinates(s, eta, nu);
  return eta;
}

TEST(Plant, AgreesWithEquation12WhereItIsRegular) {
  // 20 s with a time-varying force, both damping models, at 1 kHz. Both integrators are
  // 4th order with local error ~1e-15; the measured gap is ~1e-9 m, the bound 1e-6 m/rad.
  for (auto model : {SwingDampingModel::kAngles, SwingDampingModel::kIsotropic}) {
    SlungParams p;
    p.load.damping = 0.1;
    p.load.damping_model = model;
    PlantState s = swinging(0.3, -0.4, 0.2, 0.5);
    Vec5 eta, nu;
    generalized_coordinates(s, eta, nu);
    const double h = 1e-3;
    double worst = 0.0;
    for (int i = 0; i < 20000; ++i) {
      const double t = i * h;
      const Vec3 F(2.0 * std::sin(0.7 * t), -1.5 * std::cos(0.4 * t),
                   -p.total_mass() * p.gravity + std::sin(t));
      const Vec3 w(0.8, -0.5, 0.0);
      plant_rk4_step(s, PlantInput{F, w}, p, h);
      eq12_rk4_step(eta, nu, F, w, p, h);
      worst = std::max(worst, (eta_of(s) - eta).cwiseAbs().maxCoeff());
    }
    EXPECT_LT(worst, 1e-6);
  }
}

TEST(Plant, Rk4ConvergesAtFourthOrder) {
  // error against a 1e-4 s reference at t = 5 s; halving h must cut it by ~16
  SlungParams p;
  const PlantInput u{Vec3(3.0, -1.0, -30.0), Vec3(0.5, 0.5, 0.0)};
  auto run = [&](double h) {
    PlantState s = swinging(0.5, 0.6, -0.5, 0.8);
    const int n = static_cast<int>(std::lround(5.0 / h));
    for (int i = 0; i < n; ++i) plant_rk4_step(s, u, p, h);
    return s;
  };
  const PlantState ref = run(1e-4);
  double prev = 0.0;
  for (double h : {0.04, 0.02, 0.01}) {
    const PlantState s = run(h);
    const double err = (s.p_N - ref.p_N).norm() + (s.n_N - ref.n_N).norm();
    if (prev > 0.0) {
      const double order = std::log2(prev / err);
      EXPECT_GT(order, 3.7) << "h=" << h;
      EXPECT_LT(order, 4.4) << "h=" << h;
    }
    prev = err;
  }
}

TEST(Plant, RegularWithTheLoadStraightOutSideways) {
  // theta_L = pi/2 (load straight out north) is singular for eq. (12) but not here
  SlungParams p;
  for (auto model : {SwingDampingModel::kAngles, SwingDampingModel::kIsotropic}) {
    p.load.damping_model = model;
    PlantState s;
    s.p_N = Vec3(0, 0, -10);
    s.n_N = Vec3(1, 0, 0);
    s.n_dot_N = Vec3(0, 0.3, -0.2);
    for (int i = 0; i < 5000; ++i) {
      plant_rk4_step(s, PlantInput{Vec3(0, 0, -p.total_mass() * p.gravity), Vec3::Zero()}, p, 1e-3);
      ASSERT_TRUE(s.p_N.allFinite() && s.n_N.allFinite() && s.n_dot_N.allFinite());
      ASSERT_NEAR(s.n_N.norm(), 1.0, 1e-12);
    }
  }
}

TEST(Plant, LoadVelocityIsTheRateOfTheLoadPosition) {
  SlungParams p;
  const PlantState s = swinging(0.4, -0.3, 0.6, 0.2);
  const PlantDerivative d = plant_derivative(s, PlantInput{}, p);
  // central difference of p + L n along the state's own motion
  const double h = 1e-6;
  PlantState fwd = s, back = s;
  fwd.p_N += h * d.p_dot;
  fwd.n_N += h * d.n_dot;
  back.p_N -= h * d.p_dot;
  back.n_N -= h * d.n_dot;
  const Vec3 rate = (load_position(fwd, p) - load_position(back, p)) / (2 * h);
  EXPECT_LT((load_velocity(s, p.load.length) - rate).norm(), 1e-8);
}

TEST(Plant, TensionAtRestIsTheLoadWeight) {
  SlungParams p;
  PlantState s;
  const double T =
      cable_tension(s, PlantInput{Vec3(0, 0, -p.total_mass() * p.gravity), Vec3::Zero()}, p);
  EXPECT_NEAR(T, p.load.mass * p.gravity, 1e-12);
}

}  // namespace
}  // namespace slung
