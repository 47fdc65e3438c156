#include "slung/io/ros2_cdr.hpp"

#include <cstring>

namespace slung::io::ros2 {

namespace {

// a CDR stream after its encapsulation header; offsets in messages count from the message's
// first byte (the header's)
class Cdr {
 public:
  Cdr(std::span<const std::uint8_t> b, const std::string& where) : b_(b), where_(where) {
    if (b.size() < 4) bad(0, "shorter than the CDR encapsulation header (4 bytes)");
    if (b[0] != 0x00 || b[1] > 0x01)
      bad(0, "encapsulation kind 0x" + hex(b[0]) + hex(b[1]) +
                 " is not plain CDR (0x0000 big-endian, 0x0001 little-endian)");
    little_ = b[1] == 0x01;
  }

  std::uint64_t uint(std::size_t n, const char* what) {
    align(n, what);
    need(n, what);
    std::uint64_t v = 0;
    const std::uint8_t* p = b_.data() + 4 + pos_;
    if (little_)
      for (std::size_t i = n; i-- > 0;) v = (v << 8) | p[i];
    else
      for (std::size_t i = 0; i < n; ++i) v = (v << 8) | p[i];
    pos_ += n;
    return v;
  }
  double f64(const char* what) {
    const std::uint64_t u = uint(8, what);
    double d;
    std::memcpy(&d, &u, 8);
    return d;
  }
  Vec3 vec3(const char* what) {
    const double x = f64(what), y = f64(what), z = f64(what);
    return Vec3(x, y, z);
  }
  void skip_f64(std::size_t n, const char* what) {
    for (std::size_t i = 0; i < n; ++i) f64(what);
  }
  std::string str(const char* what) {
    align(4, what);
    const std::size_t at = pos_;  // the length's offset, named in a refusal
    const std::uint64_t n = uint(4, what);
    if (n > b_.size() - 4 - pos_)
      bad(4 + at, std::string(what) + ": a string of " + std::to_string(n) +
                      " bytes runs past the end of the message (" +
                      std::to_string(b_.size() - 4 - pos_) + " bytes left after its length)");
    std::string s(reinterpret_cast<const char*>(b_.data() + 4 + pos_), static_cast<std::size_t>(n));
    pos_ += static_cast<std::size_t>(n);
    if (!s.empty() && s.back() == '\0') s.pop_back();
    return s;
  }
  Header header() {
    Header h;
    h.sec = static_cast<std::int32_t>(uint(4, "header.stamp.sec"));
    h.nanosec = static_cast<std::uint32_t>(uint(4, "header.stamp.nanosec"));
    h.frame_id = str("header.frame_id");
    return h;
  }

 private:
  static std::string hex(std::uint8_t v) {
    const char* d = "0123456789abcdef";
    return std::string{d[v >> 4], d[v & 15]};
  }
  [[noreturn]] void bad(std::size_t at, const std::string& why) const {
    throw McapError(where_ + ": CDR byte " + std::to_string(at) + ": " + why);
  }
  void align(std::size_t n, const char* what) {
    const std::size_t p = (pos_ + n - 1) / n * n;
    if (p > b_.size() - 4) bad(4 + pos_, std::string(what) + ": the padding runs past the end");
    pos_ = p;
  }
  void need(std::uint64_t n, const char* what) const {
    if (n > b_.size() - 4 - pos_)
      bad(4 + pos_, std::string(what) + " of " + std::to_string(n) +
                        " bytes runs past the end of the message (" +
                        std::to_string(b_.size() - 4 - pos_) + " bytes left)");
  }

  std::span<const std::uint8_t> b_;
  const std::string& where_;
  bool little_ = true;
  std::size_t pos_ = 0;  // after the encapsulation header
};

void quaternion(Cdr& c, double& x, double& y, double& z, double& w) {
  x = c.f64("orientation.x");
  y = c.f64("orientation.y");
  z = c.f64("orientation.z");
  w = c.f64("orientation.w");
}

}  // namespace

Type type_of(const std::string& schema) {
  std::string s = schema;
  const auto m = s.find("/msg/");
  if (m != std::string::npos) s.erase(m, 4);
  if (s == "geometry_msgs/PoseStamped") return Type::kPoseStamped;
  if (s == "geometry_msgs/PoseWithCovarianceStamped") return Type::kPoseWithCovarianceStamped;
  if (s == "geometry_msgs/TransformStamped") return Type::kTransformStamped;
  if (s == "nav_msgs/Odometry") return Type::kOdometry;
  if (s == "geometry_msgs/PointStamped") return Type::kPointStamped;
  if (s == "sensor_msgs/Imu") return Type::kImu;
  return Type::kNone;
}

bool is_pose(Type t) { return t != Type::kNone && t != Type::kImu; }

Pose decode_pose(Type type, std::span<const std::uint8_t> b, const std::string& where) {
  Cdr c(b, where);
  Pose p;
  p.header = c.header();
  switch (type) {
    case Type::kTransformStamped:
      p.child_frame_id = c.str("child_frame_id");
      p.position = c.vec3("transform.translation");
      quaternion(c, p.qx, p.qy, p.qz, p.qw);
      p.has_orientation = true;
      break;
    case Type::kOdometry:
      p.child_frame_id = c.str("child_frame_id");
      [[fallthrough]];
    case Type::kPoseStamped:
    case Type::kPoseWithCovarianceStamped:
      p.position = c.vec3("pose.position");
      quaternion(c, p.qx, p.qy, p.qz, p.qw);
      p.has_orientation = true;
      break;
    case Type::kPointStamped:
      p.position = c.vec3("point");
      break;
    default:
      throw McapError(where + ": not a pose-like message type");
  }
  return p;
}

Imu decode_imu(std::span<const std::uint8_t> b, const std::string& where) {
  Cdr c(b, where);
  Imu u;
  u.header = c.header();
  quaternion(c, u.qx, u.qy, u.qz, u.qw);
  u.has_orientation = c.f64("orientation_covariance") != -1.0;
  c.skip_f64(8, "orientation_covariance");
  u.angular_velocity = c.vec3("angular_velocity");
  c.skip_f64(9, "angular_velocity_covariance");
  u.linear_acceleration = c.vec3("linear_acceleration");
  c.skip_f64(9, "linear_acceleration_covariance");
  return u;
}

}  // namespace slung::io::ros2
