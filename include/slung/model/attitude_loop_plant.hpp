#pragma once
// The attitude_loop plant: the force F goes through the Appendix A set-point to an
// autopilot-like attitude loop at the plant rate (model/attitude.hpp: the command, the
// motors' lag, the rigid body), and the thrust along body -z moves the plant of
// eqs. (12)-(19). Its parameters (AttitudeLoopParams), fields (plant.attitude.*) and factory
// sit here.

#include <string>

#include "slung/core/part_params.hpp"
#include "slung/model/plant_model.hpp"

namespace slung {

/// The key of AttitudeLoopParams in the plant's PartParams.
inline constexpr const char* kAttitudeLoopKey = "attitude";

/// Thrust and body together over dt [s] under the motors' thrust and torque now (the
/// attitude loop's step after its command and motors, and slung physics' rotors').
void rigid_body_step(PlantState& plant, AttitudeState& body, const PlantEnvironment& environment,
                     const SlungParams& system, const AttitudeLoopParams& params, double dt);

class AttitudeLoopPlant final : public PlantModel {
 public:
  explicit AttitudeLoopPlant(const AttitudeLoopParams& params) : p_(params) {}
  const char* name() const override { return kAttitudeLoopPlant; }
  bool has_body() const override { return true; }
  /// The autopilot at the plant rate: command, motors, then thrust and body together.
  void step(PlantState& plant, AttitudeState& body, const Vec3& force_N,
            const AttitudeSetpoint& setpoint, const PlantEnvironment& environment,
            const SlungParams& system, double dt) const override;
  Vec3 applied_force(const AttitudeState& body, const Vec3&) const override {
    return thrust_force(body);
  }
  /// The attitude (a rotation vector from level), the body rates and, with a motor lag,
  /// the motors' thrust and torque.
  void visit_body(StateVisitor& v, AttitudeState& body,
                  const Eigen::Quaterniond& level) const override;
  const AttitudeLoopParams& params() const { return p_; }

  /// The fields below plant.* (attitude.inertia, ...).
  static void fields(ParamFieldSink& sink);

 private:
  AttitudeLoopParams p_;
};

/// The attitude_loop part (plant.type attitude_loop).
PlantPart attitude_loop_plant_part();

}  // namespace slung
