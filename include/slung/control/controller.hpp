#pragma once
// The interface every position controller implements: from the measured state and the
// reference to the force F_N that the Appendix A mapping turns into an attitude set-point.
// A step never throws, never allocates and never writes a non-finite number; bad input
// holds the last valid force and says why (ControlStatus).

#include "slung/control/backstepping.hpp"

namespace slung {

/// Which controller a flight controller runs.
enum class ControllerType : unsigned char {
  kBackstepping,    ///< Theorem 1
  kOpenLoop,        ///< replay a force history (no feedback)
  kPid,             ///< load-unaware cascaded position control (cascade_pid.hpp)
  kArduPilotSlung,  ///< the cascade with ArduPilot's slung-payload law (ardupilot_slung.hpp)
  kGeometric,       ///< Sreenath-Lee-Kumar load-position control (geometric.hpp)
  kLqr,             ///< LQR with integral action on the hover linearization (lqr.hpp)
};
/// controller.type's name of a type ("backstepping", "pid", ...).
const char* to_string(ControllerType type);

class Controller {
 public:
  virtual ~Controller() = default;
  /// Start from the state at t = 0 (input.eta, input.nu) at rest on its reference.
  virtual void start(const ControllerInput& initial) = 0;
  /// One control step of length dt [s] at time input.t.
  virtual ControlStatus step(const ControllerInput& input, double dt, ControllerOutput& output) = 0;
  /// Lower-case name, as in controller.type.
  virtual const char* name() const = 0;
};

/// Theorem 1 behind the interface.
class BacksteppingLaw final : public Controller {
 public:
  BacksteppingLaw(const SlungParams& model, const BacksteppingGains& gains) : law_(model, gains) {}
  /// alpha_4:5 starts at the measured load rates, so that z2 = 0 at t = 0; w_hat at zero.
  void start(const ControllerInput& initial) override {
    law_.reset(Vec3::Zero(), initial.nu.tail<2>());
  }
  ControlStatus step(const ControllerInput& input, double dt, ControllerOutput& output) override {
    return law_.update(input, dt, output);
  }
  const char* name() const override { return "backstepping"; }
  const BacksteppingController& law() const { return law_; }

 private:
  BacksteppingController law_;
};

}  // namespace slung
