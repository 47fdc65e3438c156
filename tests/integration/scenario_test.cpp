// Scenario loading: defaults, overrides, round trip, and one clear error per bad input.

#include <gtest/gtest.h>

#include <algorithm>
#include <fstream>
#include <sstream>

#include "slung/analysis/metrics.hpp"
#include "slung/analysis/run_loop.hpp"
#include "slung/io/log_csv.hpp"
#include "slung/io/scenario_yaml.hpp"

namespace slung::io {
namespace {

std::string error_of(const std::string& yaml, const std::vector<std::string>& sets = {}) {
  try {
    parse_scenario(yaml, sets, "test.yaml");
  } catch (const ScenarioError& e) {
    return e.what();
  }
  return "";
}

void expect_error(const std::string& yaml, const std::vector<std::string>& parts,
                  const std::vector<std::string>& sets = {}) {
  const std::string msg = error_of(yaml, sets);
  ASSERT_FALSE(msg.empty()) << "accepted: " << yaml;
  EXPECT_EQ(msg.find('\n'), std::string::npos) << msg;
  for (const auto& p : parts)
    EXPECT_NE(msg.find(p), std::string::npos) << "'" << p << "' not in: " << msg;
}

TEST(Scenario, EmptyFileGivesTheDefaults) {
  const Scenario s = parse_scenario("", {}, "empty");
  EXPECT_DOUBLE_EQ(s.system.vehicle.mass, 2.5);
  EXPECT_DOUBLE_EQ(s.system.load.mass, 0.25);
  EXPECT_DOUBLE_EQ(s.system.load.length, 4.2);
  EXPECT_DOUBLE_EQ(s.gains.K2(3, 3), 1.0);
  EXPECT_DOUBLE_EQ(s.gains.K2(0, 0), 5.0);
  EXPECT_EQ(s.route.waypoints.size(), 1u);
  EXPECT_EQ(s.route.waypoints[0], Vec3(20, 0, -10));
  EXPECT_DOUBLE_EQ(resolve(s).controller.attitude.hover_force, 2.75 * 9.81);
}

TEST(Scenario, OverridesByDottedPath) {
  const Scenario s = parse_scenario("load: {length: 4.2}\n",
                                    {"wind.mean=[1.5,-1,0]", "load.length=3.8",
                                     "controller.K2=[6,6,6,2,2]", "mission.step=[0,10,0]"},
                                    "t");
  EXPECT_EQ(s.wind_N, Vec3(1.5, -1, 0));
  EXPECT_DOUBLE_EQ(s.system.load.length, 3.8);
  EXPECT_DOUBLE_EQ(s.gains.K2(4, 4), 2.0);
  EXPECT_EQ(s.route.waypoints[0], Vec3(0, 10, -10));
}

TEST(Scenario, FullGainMatricesAreAccepted) {
  const Scenario s =
      parse_scenario("controller:\n  K1: [[1, 0.1, 0], [0.1, 1, 0], [0, 0, 1]]\n", {}, "t");
  EXPECT_DOUBLE_EQ(s.gains.K1(0, 1), 0.1);
  expect_error("controller:\n  K1: [[1, 0.1, 0], [0.2, 1, 0], [0, 0, 1]]\n",
               {"controller.K1", "symmetric"});
  expect_error("controller:\n  K1: [[1, 2, 0], [2, 1, 0], [0, 0, 1]]\n",
               {"controller.K1", "positive definite"});
}

TEST(Scenario, EffectiveYamlReadsBackToTheSameScenario) {
  const Scenario a =
      parse_scenario("name: rt\nmission: {type: waypoints, waypoints: [[1,2,-3],[4,5,-6]]}\n",
                     {"controller.K1=[[1,0.1,0],[0.1,1,0],[0,0,1]]", "load.damping_model=isotropic",
                      "controller.yaw_deg=12.5", "simulation.initial.load_angles_deg=[5,-7]"},
                     "t");
  const Scenario b = parse_scenario(scenario_to_yaml(a), {}, "roundtrip");
  EXPECT_EQ(b.name, "rt");
  EXPECT_EQ(a.gains.K1, b.gains.K1);
  EXPECT_EQ(a.gains.K2, b.gains.K2);
  EXPECT_EQ(a.route.waypoints, b.route.waypoints);
  EXPECT_EQ(b.system.load.damping_model, SwingDampingModel::kIsotropic);
  EXPECT_DOUBLE_EQ(a.yaw, b.yaw);
  EXPECT_DOUBLE_EQ(a.initial.load.theta, b.initial.load.theta);
  EXPECT_EQ(scenario_to_yaml(a), scenario_to_yaml(b));
}

TEST(Scenario, BadInputIsRejectedWithFieldValueAndRange) {
  expect_error("vehicle: {mass: -1}\n", {"vehicle.mass", "-1", "(0, inf)", "kg"});
  expect_error("load: {length: 0}\n", {"load.length", "0", "(0, inf)"});
  expect_error("load: {mass: .nan}\n", {"load.mass", "NaN"});
  expect_error("load: {mass: heavy}\n", {"load.mass", "heavy", "expected a number"});
  expect_error("load: {massive: 1}\n", {"unknown key 'load.massive'", "mass, length, damping"});
  expect_error("lod: {mass: 1}\n", {"unknown key 'lod'"});
  expect_error("wind: {mean: [1, 2]}\n", {"wind.mean", "list of 3 numbers"});
  expect_error("load: 3\n", {"load", "expected a map"});
  expect_error("simulation: {control_rate: 50, plant_rate: 1234}\n",
               {"simulation.plant_rate = 1234", "integer multiple", "control_rate = 50"});
  expect_error("reference: {v_max: 0}\n", {"reference.v_max", "(0, inf)"});
  expect_error("reference: {v_max: .inf}\n", {"reference.v_max", "must be finite"});
  expect_error("load: {damping_model: viscous}\n",
               {"load.damping_model = viscous", "angles, isotropic"});
  expect_error("mission: {type: waypoints}\n", {"mission.waypoints is missing"});
  expect_error("mission: {waypoints: [[1,2,3]]}\n", {"mission.type = step"});
  expect_error("controller: {attitude: {hover_thrust: 0.99}}\n", {"hover_thrust", "0.99"});
  expect_error("a: [1\n", {"not valid YAML"});
  expect_error("", {"--set", "unknown key 'load.colour'"}, {"load.colour=red"});
  expect_error("", {"--set", "path=value"}, {"load.length"});
  expect_error("", {"load.length", "-2"}, {"load.length=-2"});
  expect_error("damping: {mode: zv+foo}\n",
               {"damping.mode = zv+foo", "not a damping mode", "zv, zvd, ei"});
  expect_error("damping: {sigmoid: {p_c: 1.5}}\n", {"damping.sigmoid.p_c", "[0, 1]"});
  expect_error("analysis: {residual_window: all}\n",
               {"analysis.residual_window = all", "after_arrival, route"});
  // the source is named
  expect_error("vehicle: {mass: -1}\n", {"test.yaml: "});
}

TEST(Scenario, MissingFileIsNamed) {
  try {
    load_scenario("/nonexistent/dir/x.yaml");
    FAIL();
  } catch (const ScenarioError& e) {
    EXPECT_NE(std::string(e.what()).find("/nonexistent/dir/x.yaml: cannot read the scenario file"),
              std::string::npos);
  }
}

TEST(Scenario, ShippedScenariosLoad) {
  for (const char* f : {"step.yaml", "step_paper20hz.yaml", "step_damped.yaml"}) {
    const Scenario s = load_scenario(std::string(SLUNG_SOURCE_DIR) + "/scenarios/" + f);
    EXPECT_EQ(s.route.waypoints[0], Vec3(20, 0, -10)) << f;
    EXPECT_EQ(s.wind_N, Vec3(1.5, -1, 0)) << f;
  }
  const Scenario damped =
      load_scenario(std::string(SLUNG_SOURCE_DIR) + "/scenarios/step_damped.yaml");
  EXPECT_EQ(to_string(damped.damping.mode), "zv+df+sigmoid");
  EXPECT_FALSE(damped.damping.tuning_length.has_value());  // auto, as written
  const SwingDampingParams tuned = resolve(damped).controller.damping;
  EXPECT_DOUBLE_EQ(tuned.tuning_length, 4.2);  // resolved from load.length
  EXPECT_NEAR(tuned.omega_n, std::sqrt(9.81 / 4.2), 1e-15);
  for (const char* f : {"step_flight.yaml", "figure8_flight.yaml"}) {
    const Scenario fl = load_scenario(std::string(SLUNG_SOURCE_DIR) + "/scenarios/" + f);
    EXPECT_EQ(fl.plant_type, kAttitudeLoopPlant) << f;
    EXPECT_TRUE(fl.sensors.enabled) << f;
    EXPECT_GT(fl.wind_field.turbulence.wind_speed_20ft, 0.0) << f;
    const double speed = fl.wind_field.velocity_N.norm();
    EXPECT_GE(speed, 3.0) << f;  // 3-4 m/s mean wind (Sec. 5.1)
    EXPECT_LE(speed, 4.0) << f;
  }
  const Scenario f8 = load_scenario(std::string(SLUNG_SOURCE_DIR) + "/scenarios/figure8.yaml");
  EXPECT_EQ(f8.route.waypoints.size(), 16u);
  EXPECT_DOUBLE_EQ(f8.route.start_delay, 20.0);
  EXPECT_EQ(f8.analysis.residual_window, ResidualWindow::kRoute);
}

TEST(Benchmark, EveryControllerCompletesEveryCaseWithoutAFault) {
  // the cases of docs/benchmarks.md (tools/benchmark.py), each controller in modes none and
  // zv+df+sigmoid at the tuned values: no control step faults, and every run completes but
  // the ones whose swing grows after the arrival (status unstable, docs/outputs.md): the
  // 3.4 m cable that every controller and the damping believe 4.2 m long, with the
  // delayed feedback (the paper's law there is UNSTABLE by analyze too: swing damping ratio
  // -0.027), and ardupilot_slung's law with the delayed feedback on the second vehicle (it
  // grows into an 81 deg swing); and the geometric law with the delayed feedback, which
  // ends swing_exceeded or saturated in each
  const std::string dir = std::string(SLUNG_SOURCE_DIR) + "/scenarios/";
  const std::vector<std::string> tuned = {
      "controller.pid.vel_p_xy=2", "controller.ardupilot_slung.vel_p=0.1",
      "controller.geometric.cable_frequency=4", "controller.lqr.angle_deg=10"};
  struct Case {
    std::string file;
    std::vector<std::string> sets;
    std::vector<std::string> unstable;  // controllers that end unstable in zv+df+sigmoid
  };
  const std::vector<Case> cases = {
      {"step.yaml", {}, {}},
      {"figure8.yaml", {}, {}},
      {"step_flight.yaml", {}, {}},
      {"figure8_flight.yaml", {}, {}},
      {"step_flight.yaml",
       {"load.length=3.4", "controller.model.load_length=4.2"},
       {"backstepping", "pid", "ardupilot_slung", "lqr"}},
      {"step_flight.yaml", {"load.length=5.0", "controller.model.load_length=4.2"}, {}},
      {"step_flight.yaml", {"load.mass=0.5"}, {}},
      {"small_quad_flight.yaml", {}, {"ardupilot_slung"}}};
  for (const Case& k : cases)
    for (const char* controller : {"backstepping", "pid", "ardupilot_slung", "geometric", "lqr"})
      for (const char* mode : {"none", "zv+df+sigmoid"}) {
        std::vector<std::string> sets = k.sets;
        sets.insert(sets.end(), tuned.begin(), tuned.end());
        sets.push_back(std::string("controller.type=") + controller);
        sets.push_back(std::string("damping.mode=") + mode);
        const RunMetrics m = run(resolve(load_scenario(dir + k.file, sets)));
        const bool damped = std::string(mode) == "zv+df+sigmoid";
        const bool unstable = damped && std::find(k.unstable.begin(), k.unstable.end(),
                                                  controller) != k.unstable.end();
        // the geometric law with the delayed feedback fails in every case (issue 24: an
        // 80 deg peak and 43 s at the tilt limit as flown, once reported completed); its
        // status says so: swing_exceeded, or saturated where the swing stays below 60 deg
        const bool fails = damped && !unstable && std::string(controller) == "geometric";
        if (fails)
          EXPECT_TRUE(m.status == RunStatus::kSwingExceeded || m.status == RunStatus::kSaturated)
              << k.file << " " << k.sets.size() << " " << to_string(m.status);
        else
          EXPECT_EQ(m.status, unstable ? RunStatus::kUnstable : RunStatus::kCompleted)
              << k.file << " " << k.sets.size() << " " << controller << " " << mode;
        EXPECT_EQ(m.controller_faults, 0u) << k.file << " " << controller << " " << mode;
      }
}

std::string read_file(const std::string& path) {
  std::ifstream in(path);
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

TEST(Docs, EveryScenarioFieldAndLogColumnIsDocumented) {
  const std::string scen = read_file(std::string(SLUNG_SOURCE_DIR) + "/docs/scenarios.md");
  ASSERT_FALSE(scen.empty());
  for (const auto& f : scenario_fields())
    EXPECT_NE(scen.find("`" + f.path + "`"), std::string::npos) << f.path;
  const std::string outputs = read_file(std::string(SLUNG_SOURCE_DIR) + "/docs/outputs.md");
  ASSERT_FALSE(outputs.empty());
  for (const auto& c : log_columns())
    EXPECT_NE(outputs.find("`" + c.name + "`"), std::string::npos) << c.name;
}

}  // namespace
}  // namespace slung::io
