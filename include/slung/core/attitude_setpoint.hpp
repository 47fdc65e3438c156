#pragma once
// What a flight controller asks of the autopilot: attitude and thrust (paper Appendix A).

#include "slung/core/types.hpp"

namespace slung {

struct AttitudeSetpoint {
  double roll = 0.0;          ///< phi_d [rad]
  double pitch = 0.0;         ///< theta_d [rad]
  double yaw = 0.0;           ///< psi_d [rad]
  double thrust = 0.0;        ///< f, normalized [-] in [thrust_min, thrust_max]
  double thrust_force = 0.0;  ///< k_f f [N]
  bool tilt_limited = false;
  bool thrust_limited = false;
};

}  // namespace slung
