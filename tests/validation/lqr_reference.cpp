// Prints slung's LQR design (tests/validation/test_lqr.py) as JSON: the discrete model Ad,
// Bd, the weights Q, R, the Riccati solution P and the gain K, for the paper's vehicle and
// for a second one (1.2 kg quadrotor, 0.3 kg load on 1.5 m), so that an independent solver
// (SciPy's solve_discrete_are) can check them.

#include <cstdio>
#include <string>

#include "slung/control/lqr.hpp"

namespace {

std::string matrix(const Eigen::MatrixXd& m) {
  std::string s = "[";
  char b[40];
  for (Eigen::Index i = 0; i < m.rows(); ++i) {
    s += i ? ",[" : "[";
    for (Eigen::Index j = 0; j < m.cols(); ++j) {
      std::snprintf(b, sizeof b, "%s%.17g", j ? "," : "", m(i, j));
      s += b;
    }
    s += "]";
  }
  return s + "]";
}

}  // namespace

int main() {
  slung::SlungParams paper;
  slung::SlungParams small;
  small.vehicle.mass = 1.2;
  small.load.mass = 0.3;
  small.load.length = 1.5;
  std::printf("[");
  bool first = true;
  for (const auto& [name, model] : {std::pair{"paper", paper}, std::pair{"small", small}}) {
    for (double T : {0.02, 0.05}) {
      const slung::LqrDesign d = slung::design_lqr(model, slung::LqrWeights{}, T);
      std::printf(
          "%s{\"vehicle\":\"%s\",\"T\":%g,\"converged\":%s,\"Ad\":%s,\"Bd\":%s,\"Q\":%s,"
          "\"R\":%s,\"P\":%s,\"K\":%s}",
          first ? "" : ",", name, T, d.converged ? "true" : "false", matrix(d.Ad).c_str(),
          matrix(d.Bd).c_str(), matrix(d.Q).c_str(), matrix(d.R).c_str(), matrix(d.P).c_str(),
          matrix(Eigen::MatrixXd(d.K)).c_str());
      first = false;
    }
  }
  std::printf("]\n");
  return 0;
}
