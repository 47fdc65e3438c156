// Mechanical identities of the Kane model (12)-(19), and agreement with an independent
// sympy KanesMethod derivation (tools/gen_kane_reference.py -> tests/data).

#include <gtest/gtest.h>

#include <Eigen/Eigenvalues>
#include <fstream>
#include <random>
#include <sstream>

#include "slung/model/kane.hpp"

namespace slung {
namespace {

struct Sample {
  Vec5 eta, nu;
};

Sample random_sample(std::mt19937& rng, double max_theta = 1.5) {
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  Sample s;
  s.eta << 10 * u(rng), 10 * u(rng), -10 + 5 * u(rng), 1.5 * u(rng), max_theta * u(rng);
  s.nu << 4 * u(rng), 4 * u(rng), 2 * u(rng), 2 * u(rng), 2 * u(rng);
  return s;
}

SlungParams table1() { return SlungParams{}; }

TEST(Model, MassMatrixIsSymmetricPositiveDefinite) {
  std::mt19937 rng(1);
  for (double eps : {0.0, 1e-3}) {
    for (int i = 0; i < 1000; ++i) {
      const Sample s = random_sample(rng);
      const Mat5 M = mass_matrix(s.eta, table1(), eps);
      // exactly symmetric: each off-diagonal entry is written once, mirrored
      EXPECT_EQ((M - M.transpose()).cwiseAbs().maxCoeff(), 0.0);
      const double min_eig = Eigen::SelfAdjointEigenSolver<Mat5>(M).eigenvalues().minCoeff();
      EXPECT_GT(min_eig, 0.0) << "theta=" << s.eta(4);
    }
  }
}

TEST(Model, DesignModelIsRegularAtTheSingularity) {
  // M* is singular at theta = pi/2 (eq. (13)); the epsilon term (18) keeps M invertible
  Vec5 eta;
  eta << 0, 0, 0, 0.3, M_PI / 2;
  const double min_true =
      Eigen::SelfAdjointEigenSolver<Mat5>(mass_matrix(eta, table1(), 0.0)).eigenvalues().minCoeff();
  const double min_design = Eigen::SelfAdjointEigenSolver<Mat5>(mass_matrix(eta, table1(), 1e-3))
                                .eigenvalues()
                                .minCoeff();
  EXPECT_LT(std::abs(min_true), 1e-12);
  EXPECT_GT(min_design, 1e-4);
}

TEST(Model, MdotMinusTwoCIsSkewSymmetric) {
  // dM/dt along the motion by central differences; with h = 1e-5 the truncation error is
  // ~h^2 |M'''| |nu|^3 ~ 1e-8 and round-off ~1e-16 |M| / h ~ 1e-10, so 1e-7 is a safe bound
  std::mt19937 rng(2);
  const double h = 1e-5;
  for (double eps : {0.0, 1e-3, 0.5}) {
    for (int i = 0; i < 500; ++i) {
      const Sample s = random_sample(rng);
      const Mat5 Mdot = (mass_matrix(s.eta + h * s.nu, table1(), eps) -
                         mass_matrix(s.eta - h * s.nu, table1(), eps)) /
                        (2 * h);
      const Mat5 N = Mdot - 2.0 * coriolis_matrix(s.eta, s.nu, table1(), eps);
      EXPECT_LT((N + N.transpose()).cwiseAbs().maxCoeff(), 1e-7) << "eps=" << eps;
    }
  }
}

TEST(Model, SkewSymmetryFailsWithThePrintedRowOneOfC) {
  // the transcription's row 1 of (14) has -L m_L s(theta) dtheta in column 4; correction 1
  // of docs/model.md moves it to column 5. The identity detects the difference, so the test
  // above can fail.
  std::mt19937 rng(3);
  const Sample s = random_sample(rng);
  const double h = 1e-5;
  const Mat5 Mdot =
      (mass_matrix(s.eta + h * s.nu, table1()) - mass_matrix(s.eta - h * s.nu, table1())) / (2 * h);
  Mat5 C = coriolis_matrix(s.eta, s.nu, table1());
  std::swap(C(0, 3), C(0, 4));
  const Mat5 N = Mdot - 2.0 * C;
  EXPECT_GT((N + N.transpose()).cwiseAbs().maxCoeff(), 1e-3);
}

TEST(Model, CoriolisVanishesAtZeroVelocity) {
  std::mt19937 rng(4);
  for (int i = 0; i < 200; ++i) {
    const Sample s = random_sample(rng);
    EXPECT_EQ(coriolis_matrix(s.eta, Vec5::Zero(), table1(), 1e-3).cwiseAbs().maxCoeff(), 0.0);
  }
}

TEST(Model, GravityIsTheGradientOfThePotential) {
  // central differences of V: error ~h^2 |V'''| ~ 1e-9 for |V| ~ 300 J
  std::mt19937 rng(5);
  const double h = 1e-5;
  for (int i = 0; i < 200; ++i) {
    const Sample s = random_sample(rng);
    const Vec5 G = gravity_vector(s.eta, table1());
    for (int j = 0; j < 5; ++j) {
      Vec5 e = Vec5::Zero();
      e(j) = h;
      const double dV =
          (potential_energy(s.eta + e, table1()) - potential_energy(s.eta - e, table1())) / (2 * h);
      EXPECT_NEAR(G(j), dV, 1e-6);
    }
  }
}

TEST(Model, PowerBalanceWithoutDamping) {
  // dE/dt = nu^T (tau + tau_a) - nu^T D nu along (12): checks M, C and G together
  std::mt19937 rng(6);
  SlungParams p = table1();
  p.load.damping = 0.3;
  const double h = 1e-5;
  for (int i = 0; i < 100; ++i) {
    const Sample s = random_sample(rng, 1.2);
    const Vec3 F(3.0, -2.0, -20.0), w(1.0, 0.5, 0.0);
    auto energy = [&](const Vec5& eta, const Vec5& nu) {
      return kinetic_energy(eta, nu, p) + potential_energy(eta, p);
    };
    const Vec5 acc = forward_dynamics(s.eta, s.nu, F, w, p);
    const double dE =
        (energy(s.eta + h * s.nu, s.nu + h * acc) - energy(s.eta - h * s.nu, s.nu - h * acc)) /
        (2 * h);
    Vec5 tau = Vec5::Zero();
    tau.head<3>() = F + w;
    const double power = s.nu.dot(tau) - s.nu.dot(damping_matrix(p) * s.nu);
    EXPECT_NEAR(dE, power, 1e-5 * (1.0 + std::abs(power)));
  }
}

// ---- independent derivation ------------------------------------------------------------

std::vector<std::vector<double>> read_reference() {
  std::ifstream in(std::string(SLUNG_SOURCE_DIR) + "/tests/data/kane_reference.csv");
  std::vector<std::vector<double>> rows;
  std::string line;
  std::getline(in, line);  // header
  while (std::getline(in, line)) {
    std::vector<double> row;
    std::stringstream ss(line);
    for (std::string cell; std::getline(ss, cell, ',');) row.push_back(std::stod(cell));
    rows.push_back(row);
  }
  return rows;
}

TEST(Model, MatchesSympyKanesMethod) {
  const auto rows = read_reference();
  ASSERT_EQ(rows.size(), 64u);
  for (const auto& r : rows) {
    ASSERT_EQ(r.size(), 50u);
    SlungParams p;
    p.vehicle.mass = r[0];
    p.load.mass = r[1];
    p.load.length = r[2];
    p.gravity = r[3];
    Vec5 eta, nu;
    eta << r[4], r[5], r[6], r[7], r[8];
    nu << r[9], r[10], r[11], r[12], r[13];
    const Vec3 F(r[14], r[15], r[16]), w(r[17], r[18], r[19]);
    Mat5 M_ref;
    Vec5 f_ref;
    for (int i = 0; i < 5; ++i) {
      for (int j = 0; j < 5; ++j) M_ref(i, j) = r[20 + 5 * i + j];
      f_ref(i) = r[45 + i];
    }
    // both sides are double-precision evaluations of closed forms of size ~100: 1e-10
    const Mat5 M = mass_matrix(eta, p);
    EXPECT_LT((M - M_ref).cwiseAbs().maxCoeff(), 1e-10);
    Vec5 tau = Vec5::Zero();
    tau.head<3>() = F + w;
    const Vec5 forcing = tau - coriolis_matrix(eta, nu, p) * nu - gravity_vector(eta, p);
    EXPECT_LT((forcing - f_ref).cwiseAbs().maxCoeff(), 1e-9 * (1.0 + f_ref.cwiseAbs().maxCoeff()));
  }
}

}  // namespace
}  // namespace slung
