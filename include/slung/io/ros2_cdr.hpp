#pragma once
// ROS 2 messages in CDR (OMG XCDR1 as ROS 2's rmw writes it): a 4-byte encapsulation header
// (0x00 0x01: little-endian, 0x00 0x00: big-endian; the options bytes ignored), then the
// fields, each primitive aligned to its size counted from after the header; a string is a
// uint32 length counting its terminating NUL, then its bytes. Only the types a flight log
// needs, only the fields slung reads (later fields are not read). Checked: an encapsulation
// other than plain CDR, a field or a string running past the end: McapError (io/mcap_read.hpp)
// naming the offset.

#include <cstdint>
#include <span>
#include <string>

#include "slung/core/types.hpp"
#include "slung/io/mcap_read.hpp"

namespace slung::io::ros2 {

/// std_msgs/Header.
struct Header {
  std::int32_t sec = 0;  ///< builtin_interfaces/Time
  std::uint32_t nanosec = 0;
  std::string frame_id;
  double seconds() const { return sec + 1e-9 * nanosec; }
};

/// What slung reads of a pose-like message, in the message's own (ROS: ENU, FLU) frames.
struct Pose {
  Header header;
  Vec3 position = Vec3::Zero();
  double qx = 0, qy = 0, qz = 0, qw = 1;  ///< orientation, body to world
  bool has_orientation = false;           ///< false for a PointStamped
  std::string child_frame_id;             ///< TransformStamped, Odometry
};

/// sensor_msgs/Imu (FLU body).
struct Imu {
  Header header;
  double qx = 0, qy = 0, qz = 0, qw = 1;
  bool has_orientation = false;             ///< orientation_covariance[0] != -1 (REP 145)
  Vec3 angular_velocity = Vec3::Zero();     ///< [rad/s]
  Vec3 linear_acceleration = Vec3::Zero();  ///< [m/s^2], the specific force
};

/// The message types read, by their schema name with or without "/msg/".
enum class Type {
  kNone,
  kPoseStamped,                ///< geometry_msgs/PoseStamped
  kPoseWithCovarianceStamped,  ///< geometry_msgs/PoseWithCovarianceStamped
  kTransformStamped,           ///< geometry_msgs/TransformStamped
  kOdometry,                   ///< nav_msgs/Odometry
  kPointStamped,               ///< geometry_msgs/PointStamped
  kImu,                        ///< sensor_msgs/Imu
};
Type type_of(const std::string& schema_name);
bool is_pose(Type t);  ///< one of the pose-like types (all but kImu and kNone)

/// Decode (`where` prefixes the messages: the file and the record's offset).
Pose decode_pose(Type type, std::span<const std::uint8_t> cdr, const std::string& where);
Imu decode_imu(std::span<const std::uint8_t> cdr, const std::string& where);

}  // namespace slung::io::ros2
