#pragma once
// The MCAP part of the log-format role (io/flight_log.hpp): a ROS 2 bag (rosbag2's MCAP
// storage, CDR messages) or slung's own log.mcap (io/log_mcap.hpp, JSON messages).
//
// ROS 2 (REP 103/105: world ENU, body FLU; converted to NED and FRD):
//  - the IMU: sensor_msgs/Imu, linear_acceleration (the specific force) and angular_velocity;
//  - the vehicle's pose: geometry_msgs/PoseStamped, PoseWithCovarianceStamped,
//    TransformStamped or nav_msgs/Odometry (position and attitude). Without an IMU topic (a
//    motion-capture lab) the flight's IMU is the pseudo-IMU of assemble_flight_log();
//  - the payload's truth: a second pose-like topic or a geometry_msgs/PointStamped.
// Topics: those named in Ros2Topics, else by convention: the payload is the first pose-like
// channel whose topic contains "payload" or "load" (any case), the vehicle the first other
// pose-like channel, the IMU the first sensor_msgs/Imu channel (channels without messages
// passed over). Stamps: the message's header
// stamp; a zero stamp falls back to the record's log time (counted in the notes); times count
// from the first sample's stamp.
// slung's log.mcap: its /slung/log channel (every log.csv column of the step): the attitude,
// the specific force and rates where sensors.imu logged them (else the pseudo-IMU from the
// position), the velocity, the load angles as the truth's direction.

#include <cstdint>
#include <span>
#include <string>

#include "slung/io/flight_log.hpp"
#include "slung/io/mcap_read.hpp"

namespace slung::io {

/// The topics to read ("": by the convention above).
struct Ros2Topics {
  std::string vehicle, imu, payload;
};

/// The series of an MCAP file's bytes; McapError when malformed or when it has nothing to fly.
FlightSeries flight_series_from_mcap(std::span<const std::uint8_t> bytes, const std::string& name,
                                     const Ros2Topics& topics = {},
                                     const McapOptions& options = {});
/// assemble_flight_log() of the series; McapError when malformed.
FlightLog flight_log_from_mcap(std::span<const std::uint8_t> bytes, const std::string& name,
                               const Ros2Topics& topics = {});
/// The MCAP part (io/flight_log_ros2.cpp), recognized by the MCAP magic.
LogReader mcap_log_reader();

}  // namespace slung::io
