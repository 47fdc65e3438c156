// A controller and a load estimator added through their registration alone: each is one
// class, its parameter struct, its fields and its factory, registered in one line; the
// scenario loader then knows their fields, `--set` reaches them, the effective scenario
// writes them, and they fly, are analyzed and are tuned in the one loop.

#include <gtest/gtest.h>

#include <cmath>
#include <memory>
#include <stdexcept>
#include <string>

#include "slung/analysis/loop_analysis.hpp"
#include "slung/analysis/metrics.hpp"
#include "slung/analysis/run_loop.hpp"
#include "slung/control/controllers.hpp"
#include "slung/control/flight_controller.hpp"
#include "slung/estimation/load_estimator.hpp"
#include "slung/io/scenario_yaml.hpp"
#include "slung/model/plant_model.hpp"
#include "slung/sim/config.hpp"
#include "slung/sim/simulator.hpp"

namespace slung {
namespace {

// ---- a toy controller: PD on the position, hover feed-forward ---------------------------
struct ToyPdParams {
  double kp = 2.0;  ///< [1/s^2]
  double kd = 3.0;  ///< [1/s]
};

class ToyPd final : public CopyableController<ToyPd> {
 public:
  ToyPd(const SlungParams& model, const ToyPdParams& p)
      : m_(model.total_mass()), g_(model.gravity), p_(p) {}
  void start(const ControllerInput&) override {}
  ControlStatus step(const ControllerInput& in, double, ControllerOutput& out) override {
    const Vec3 e = in.eta.head<3>() - in.reference.r;
    const Vec3 de = in.nu.head<3>() - in.reference.dr;
    out.force_N = m_ * (in.reference.ddr - p_.kp * e - p_.kd * de - Vec3(0, 0, g_));
    out.position_error = e;
    out.status = ControlStatus::kOk;
    return out.status;
  }
  const char* name() const override { return "toy_pd"; }

 private:
  double m_, g_;
  ToyPdParams p_;
};

ControllerPart toy_pd_part() {
  ControllerPart part;
  part.name = "toy_pd";
  part.description = "a PD test controller";
  part.fields = [](ParamFieldSink& f) {
    f.number("toy_pd.kp", "1/s^2", positive_range(), "Toy PD: position gain",
             [](PartParams& p) -> double& { return p.get<ToyPdParams>("toy_pd").kp; });
    f.number("toy_pd.kd", "1/s", positive_range(), "Toy PD: velocity gain",
             [](PartParams& p) -> double& { return p.get<ToyPdParams>("toy_pd").kd; });
  };
  part.make = [](const FlightControllerConfig& c) -> std::unique_ptr<Controller> {
    return std::make_unique<ToyPd>(c.model, c.params.value<ToyPdParams>("toy_pd"));
  };
  return part;
}

// ---- a toy estimator: a first-order low-pass on the encoders' angles ---------------------
struct ToyLowPassParams {
  double alpha = 0.5;  ///< weight of the new sample [-]
};

class ToyLowPass final : public CopyableLoadEstimator<ToyLowPass> {
 public:
  ToyLowPass(const ToyLowPassParams& p, const LoadEstimatorContext& c)
      : alpha_(p.alpha), length_(c.model.load.length) {}
  void reset() override { started_ = false; }
  void update(const LoadEstimatorStep&, Measurement& m, LoadEstimate& e) override {
    if (!started_) held_ = m.load;
    started_ = true;
    held_.phi += alpha_ * (m.load.phi - held_.phi);
    held_.theta += alpha_ * (m.load.theta - held_.theta);
    held_.phi_dot = m.load.phi_dot;
    held_.theta_dot = m.load.theta_dot;
    m.load = held_;
    e.load = held_;
    e.length = length_;
  }
  const char* name() const override { return "toy_low_pass"; }
  // the low-pass's state, for the loop analysis (the rates pass through)
  void visit_state(StateVisitor& v) override {
    v("phi", held_.phi);
    v("theta", held_.theta);
  }

 private:
  double alpha_, length_;
  LoadAngles held_;
  bool started_ = false;
};

LoadEstimatorPart toy_low_pass_part() {
  LoadEstimatorPart part;
  part.name = "toy_low_pass";
  part.description = "a low-pass test estimator on the encoders";
  part.needs_load_angles = true;
  part.fields = [](ParamFieldSink& f) {
    f.number("toy_alpha", "-", ParamRange{0.0, 1.0, true, false},
             "Toy low-pass: weight of the new sample",
             [](PartParams& p) -> double& { return p.get<ToyLowPassParams>("toy").alpha; });
  };
  part.make = [](const PartParams& p,
                 const LoadEstimatorContext& c) -> std::unique_ptr<LoadEstimator> {
    return std::make_unique<ToyLowPass>(p.value<ToyLowPassParams>("toy"), c);
  };
  return part;
}

// ---- a toy plant: the ideal force through an actuator of gain k -------------------------
struct ToyActuatorParams {
  double gain = 1.0;  ///< force produced per newton commanded [-]
};

class ToyActuator final : public PlantModel {
 public:
  explicit ToyActuator(const ToyActuatorParams& p) : gain_(p.gain) {}
  const char* name() const override { return "toy_actuator"; }
  bool has_body() const override { return false; }
  void step(PlantState& plant, AttitudeState&, const Vec3& force_N, const AttitudeSetpoint&,
            const PlantEnvironment& environment, const SlungParams& system,
            double dt) const override {
    plant_rk4_step(plant, environment.input(plant, gain_ * force_N), system, dt);
  }
  Vec3 applied_force(const AttitudeState&, const Vec3& force_N) const override {
    return gain_ * force_N;
  }

 private:
  double gain_;
};

PlantPart toy_actuator_part() {
  return PlantPart{
      .name = "toy_actuator",
      .description = "the ideal force through an actuator gain",
      .fields =
          [](ParamFieldSink& f) {
            number_field<ToyActuatorParams>(
                f, "toy_actuator", "toy_actuator.gain", "-", ParamRange{0.5, 2.0, false, false},
                "Toy actuator: force per newton commanded", &ToyActuatorParams::gain);
          },
      .make = [](const PartParams& p) -> std::shared_ptr<const PlantModel> {
        return std::make_shared<ToyActuator>(p.value<ToyActuatorParams>("toy_actuator"));
      }};
}

// registered once for the whole test program, before any scenario is read
void register_toys() {
  static const bool done = [] {
    register_controller(toy_pd_part());
    register_load_estimator(toy_low_pass_part());
    register_plant(toy_actuator_part());
    return true;
  }();
  (void)done;
}

const io::FieldInfo* field(const std::string& path) {
  for (const auto& f : io::scenario_fields())
    if (f.path == path) return &f;
  return nullptr;
}

TEST(Registration, TheToysFieldsAreScenarioFields) {
  register_toys();
  ASSERT_NE(field("controller.toy_pd.kp"), nullptr);
  EXPECT_EQ(field("controller.toy_pd.kp")->default_text, "2.0");
  ASSERT_NE(field("estimator.toy_alpha"), nullptr);
  EXPECT_EQ(field("estimator.toy_alpha")->range, "(0, 1]");
  // the choices of controller.type and estimator.type name them
  EXPECT_NE(field("controller.type")->range.find("toy_pd"), std::string::npos);
  EXPECT_NE(field("estimator.type")->range.find("toy_low_pass"), std::string::npos);
  EXPECT_TRUE(is_feedback_controller("toy_pd"));
  // a field out of its range is refused with its name, value and range
  try {
    io::parse_scenario("estimator: {type: toy_low_pass, toy_alpha: 1.5}\n", {}, "test");
    FAIL() << "accepted toy_alpha = 1.5";
  } catch (const io::ScenarioError& e) {
    EXPECT_NE(
        std::string(e.what()).find("estimator.toy_alpha = 1.5 is outside the allowed range (0, 1]"),
        std::string::npos)
        << e.what();
  }
  // a taken name is refused
  EXPECT_THROW(register_controller(toy_pd_part()), std::invalid_argument);
  EXPECT_THROW(register_load_estimator(toy_low_pass_part()), std::invalid_argument);
}

TEST(Registration, TheToysFlyFromAScenarioAndWriteBack) {
  register_toys();
  const Scenario s = io::parse_scenario(
      "controller: {type: toy_pd}\nestimator: {type: toy_low_pass}\nsimulation: {duration: 40}\n",
      {"controller.toy_pd.kp=1.5", "estimator.toy_alpha=0.25"}, "test");
  // the values reach the parts' structs
  EXPECT_EQ(s.controller_params.value<ToyPdParams>("toy_pd").kp, 1.5);
  EXPECT_EQ(s.estimator.params.value<ToyLowPassParams>("toy").alpha, 0.25);
  // the effective scenario writes them and reads back to the same values
  const Scenario back = io::parse_scenario(io::scenario_to_yaml(s), {}, "written");
  EXPECT_EQ(back.controller_type, "toy_pd");
  EXPECT_EQ(back.estimator.type, "toy_low_pass");
  EXPECT_EQ(back.controller_params.value<ToyPdParams>("toy_pd").kp, 1.5);
  EXPECT_EQ(back.estimator.params.value<ToyLowPassParams>("toy").alpha, 0.25);

  const Config c = resolve(s);
  Simulator sim(c);
  EXPECT_STREQ(sim.controller().controller().name(), "toy_pd");
  EXPECT_STREQ(sim.controller().load_estimator().name(), "toy_low_pass");
  // the angles the step flew on are the low-pass of the measured ones (alpha 0.25), computed
  // here independently of the part
  LoadAngles expected;
  bool first = true;
  double worst = 0.0;
  const RunMetrics m = run_loop(sim.loop(), c.analysis, [&](const StepRecord& r) {
    const LoadAngles& measured = r.measured.load;
    if (first) expected = measured;
    first = false;
    expected.phi += 0.25 * (measured.phi - expected.phi);
    expected.theta += 0.25 * (measured.theta - expected.theta);
    worst = std::max({worst, std::abs(r.estimate.load.phi - expected.phi),
                      std::abs(r.estimate.load.theta - expected.theta)});
  });
  EXPECT_EQ(worst, 0.0);  // the same arithmetic in the same order
  EXPECT_EQ(m.status, RunStatus::kCompleted) << to_string(m.status);
  EXPECT_LT(m.final_position_error_m, 0.1);  // a PD with kp 1.5 reaches the 20 m step
}

TEST(Registration, TheToysAreAnalyzedAndTuned) {
  // the loop analysis steps the simulator's own loop: the toys need nothing more than their
  // clone() (CopyableController / CopyableLoadEstimator) and, for the low-pass, its state
  register_toys();
  const Scenario s = io::parse_scenario(
      "controller: {type: toy_pd}\nestimator: {type: toy_low_pass}\ndamping: {mode: zv+df}\n", {},
      "test");
  const Config c = resolve(s);
  const LoopAnalysis a = analyze_loop(c);
  ASSERT_TRUE(a.model.valid) << a.model.why;
  // the low-pass's two states are in the loop, after the plant's
  int toy_states = 0;
  for (const std::string& n : a.model.state_names) toy_states += n.rfind("estimator.", 0) == 0;
  EXPECT_EQ(toy_states, 2);
  ASSERT_FALSE(a.swing_modes.empty());
  EXPECT_TRUE(std::isfinite(a.gain_margin));
  const TuneResult t = tune_damping(c);
  EXPECT_TRUE(t.found) << t.why;
  EXPECT_GT(t.evaluated, 1);
  // what the tuning claims holds in the linear model it came from
  EXPECT_TRUE(t.after.stable);
  EXPECT_GE(t.after.swing_modes.front().damping_ratio, a.swing_modes.front().damping_ratio - 1e-9);
}

TEST(Registration, AToyPlantFliesAndIsAnalyzed) {
  // a plant added through its registration alone: its field is a scenario field, the run
  // flies it (the force the plant receives is the gain times F), and the loop analysis
  // linearizes it (a stateless part: the vehicle keeps the state)
  register_toys();
  ASSERT_NE(field("plant.toy_actuator.gain"), nullptr);
  EXPECT_NE(field("plant.type")->range.find("toy_actuator"), std::string::npos);
  const Scenario s = io::parse_scenario("plant: {type: toy_actuator}\nsimulation: {duration: 30}\n",
                                        {"plant.toy_actuator.gain=1.25"}, "test");
  const Scenario back = io::parse_scenario(io::scenario_to_yaml(s), {}, "written");
  EXPECT_EQ(back.plant_type, "toy_actuator");
  EXPECT_EQ(back.plant_params.value<ToyActuatorParams>("toy_actuator").gain, 1.25);
  const Config c = resolve(s);
  Simulator sim(c);
  EXPECT_STREQ(sim.vehicle_model().plant_model().name(), "toy_actuator");
  double worst = 0.0;
  const RunMetrics m = run_loop(sim.loop(), c.analysis, [&](const StepRecord& r) {
    worst = std::max(worst, (r.applied_force_N - 1.25 * r.control.force_N).norm());
  });
  EXPECT_EQ(worst, 0.0);
  // backstepping's wind estimate takes the actuator's 25 % as a disturbance and still arrives
  EXPECT_EQ(m.status, RunStatus::kCompleted) << to_string(m.status);
  EXPECT_LT(m.final_position_error_m, 0.1);
  // at gain 1 the toy is the ideal force: the loop analysis gives the same model to the bit
  Scenario one = s;
  one.plant_params.get<ToyActuatorParams>("toy_actuator").gain = 1.0;
  Scenario ideal = s;
  ideal.plant_type = kIdealForcePlant;
  const LoopModel toy = linearize_loop(resolve(one)), reference = linearize_loop(resolve(ideal));
  ASSERT_TRUE(toy.valid) << toy.why;
  ASSERT_TRUE(reference.valid) << reference.why;
  EXPECT_EQ(toy.A, reference.A);
  EXPECT_EQ(toy.x_star, reference.x_star);
  // and at 1.25 another one, whose swing mode the analysis finds
  const LoopAnalysis a = analyze_loop(c, {}, false);
  ASSERT_TRUE(a.model.valid) << a.model.why;
  EXPECT_FALSE(a.swing_modes.empty());
  EXPECT_NE(a.model.A, reference.A);
  try {
    io::parse_scenario("plant: {type: toy_actuator, toy_actuator: {gain: 3}}\n", {}, "test");
    FAIL() << "accepted gain 3";
  } catch (const io::ScenarioError& e) {
    EXPECT_NE(std::string(e.what()).find("plant.toy_actuator.gain = 3"), std::string::npos)
        << e.what();
  }
}

}  // namespace
}  // namespace slung
