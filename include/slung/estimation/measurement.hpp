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
  /// the load angles are a new sample this step (false: held from an earlier one); the swing
  /// estimator fuses only new ones
  bool load_new = true;
  /// the payload's own position and velocity (a GNSS on the payload, as ArduPilot's
  /// slung-payload support uses); when not measured (payload_valid false) the flight
  /// controller derives them from p, v and the load angles
  Vec3 payload_p_N = Vec3::Zero();  ///< [m]
  Vec3 payload_v_N = Vec3::Zero();  ///< [m/s]
  bool payload_valid = false;
  /// the autopilot's IMU and attitude (sensors.imu): specific force and body rates in body
  /// axes (FRD), the attitude as roll, pitch, yaw; valid only with an IMU
  Vec3 specific_force_B = Vec3::Zero();  ///< [m/s^2]
  Vec3 rate_B = Vec3::Zero();            ///< [rad/s]
  Vec3 attitude_rpy = Vec3::Zero();      ///< [rad]
  bool imu_valid = false;
  /// the IMU values are a new sample this step (false: held); the swing estimator corrects
  /// only with new ones and predicts on the held ones otherwise
  bool imu_new = true;
};

}  // namespace slung
