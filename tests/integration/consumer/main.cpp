// A downstream project: a 5 s step through the installed library.
#include <cstdio>
#include <slung/analysis/run_loop.hpp>

int main() {
  slung::Scenario s;
  s.simulation.duration = 5.0;
  const slung::RunMetrics m = slung::run_scenario(s);
  std::printf("samples %zu, mean tracking error %.4f m\n", m.samples, m.tracking_error_mean_m);
  return m.samples == 251 && m.controller_faults == 0 ? 0 : 1;
}
