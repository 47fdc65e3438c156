#pragma once
// What a flight controller measures each control step (paper Sec. 5.1: GNSS/INS position and
// velocity from the autopilot, the load angles from two encoders on the gimbal).

#include "slung/core/types.hpp"
#include "slung/model/plant.hpp"

namespace slung {

struct Measurement {
  Vec3 p_N = Vec3::Zero();  ///< UAV position [m]
  Vec3 v_N = Vec3::Zero();  ///< UAV velocity [m/s]
  LoadAngles load;          ///< phi_L, theta_L [rad] and their filtered rates [rad/s]
  bool load_valid = true;   ///< false while the load angles are not measured (a dropout)
};

}  // namespace slung
