// The MCAP part of the log-format role: a ROS 2 bag's or slung's log.mcap's series.
#include <algorithm>
#include <cctype>
#include <cmath>
#include <cstring>
#include <limits>
#include <map>
#include <nlohmann/json.hpp>
#include <optional>

#include "slung/io/flight_log_mcap.hpp"
#include "slung/io/mcap_format.hpp"
#include "slung/io/ros2_cdr.hpp"
#include "slung/model/attitude.hpp"

namespace slung::io {

namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

// ENU -> NED (a swap of x and y, z negated) and FLU -> FRD (y and z negated)
const Mat3& enu_to_ned() {
  static const Mat3 T = (Mat3() << 0, 1, 0, 1, 0, 0, 0, 0, -1).finished();
  return T;
}
const Mat3& flu_to_frd() {
  static const Mat3 D = Vec3(1.0, -1.0, -1.0).asDiagonal();
  return D;
}

// roll, pitch, yaw of body FRD to NED from a quaternion of body FLU to ENU (NaN when the
// quaternion is not one)
Vec3 rpy_of(double x, double y, double z, double w) {
  const Eigen::Quaterniond q(w, x, y, z);
  if (!q.coeffs().allFinite() || !(q.norm() > 0.5) || !(q.norm() < 2.0))
    return Vec3::Constant(kNaN);
  const Mat3 R = enu_to_ned() * q.normalized().toRotationMatrix() * flu_to_frd();
  return euler_zyx(Eigen::Quaterniond(R));
}

std::string lower(std::string s) {
  for (char& c : s) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
  return s;
}
bool payload_like(const std::string& topic) {
  const std::string t = lower(topic);
  return t.find("payload") != std::string::npos || t.find("load") != std::string::npos;
}

struct PoseSample {
  std::int64_t ns;
  Vec3 p;
  Vec3 rpy;
  bool has_rpy;
};
struct ImuSample {
  std::int64_t ns;
  Vec3 f, w, rpy;
  bool has_rpy;
};

struct Track {
  McapChannel channel;
  ros2::Type type = ros2::Type::kNone;
  std::vector<PoseSample> poses;
  std::vector<ImuSample> imu;
};

// one /slung/log row's values
struct SlungRow {
  double t;
  Vec3 rpy, f, w, p, v;
  double phi, theta;
};

std::string where_of(const std::string& name, const McapMessage& m) {
  std::string s = name;
  s.append(": byte ").append(std::to_string(m.offset));
  if (m.in_chunk)
    s.append(" of the records of the chunk at byte ").append(std::to_string(m.chunk_offset));
  return s;
}

double number(const nlohmann::json& row, const char* key, const std::string& where) {
  const auto it = row.find(key);
  if (it == row.end()) throw McapError(where + ": /slung/log message without " + key);
  if (it->is_null()) return kNaN;
  if (!it->is_number()) throw McapError(where + ": /slung/log " + key + " is not a number");
  return it->get<double>();
}

FlightSeries slung_series(const std::vector<SlungRow>& rows, const std::string& name) {
  FlightSeries s;
  s.name = name;
  s.format = "MCAP (slung's log.mcap)";
  bool imu = false;
  for (const SlungRow& r : rows) imu = imu || r.f.squaredNorm() > 0.0;
  for (const SlungRow& r : rows) {
    s.attitude.push_back({r.t, r.rpy});
    if (imu)
      s.imu.push_back({r.t, r.f, r.w, r.w.allFinite()});
    else
      s.position_N.push_back({r.t, r.p});
    s.velocity_N.push_back({r.t, r.v});
    s.payload.push_back({r.t, cable_direction(r.phi, r.theta)});
  }
  s.payload_has_length = false;
  s.notes.push_back(imu ? "slung's log.mcap: the IMU of sensors.imu (imu_f, imu_w)"
                        : "slung's log.mcap without sensors.imu: the pseudo-IMU from the position");
  return s;
}

}  // namespace

FlightSeries flight_series_from_mcap(std::span<const std::uint8_t> bytes, const std::string& name,
                                     const Ros2Topics& want, const McapOptions& options) {
  std::map<std::uint16_t, Track> tracks;  // the channels of a type slung reads
  std::vector<std::uint16_t> order;       // in the order they were declared
  std::vector<SlungRow> slung_rows;
  std::size_t log_time_stamps = 0, undecoded = 0;
  std::string first_undecoded;
  McapVisitor v;
  v.channel = [&](const McapChannel& c) {
    const ros2::Type t =
        c.message_encoding == "cdr" ? ros2::type_of(c.schema_name) : ros2::Type::kNone;
    if (t == ros2::Type::kNone && !(c.topic == "/slung/log" && c.message_encoding == "json"))
      return;
    tracks[c.id] = Track{c, t, {}, {}};
    order.push_back(c.id);
  };
  // the stamp: the header's, or the log time where the header's is zero
  // (a stamp before 1970 or after 2100 is a message that does not decode: the times' arithmetic
  // stays within 64 bits)
  const auto stamp = [&](const ros2::Header& h, const McapMessage& m) -> std::int64_t {
    constexpr std::uint64_t kLatest = 4102444800ULL * 1000000000ULL;  // [ns] 2100
    if (h.sec == 0 && h.nanosec == 0) {
      if (m.log_time > kLatest)
        throw McapError(where_of(name, m) + ": log time after the year 2100");
      ++log_time_stamps;
      return static_cast<std::int64_t>(m.log_time);
    }
    if (h.sec < 0 || h.nanosec >= 1000000000U)
      throw McapError(where_of(name, m) + ": header stamp before 1970 or nanosec >= 1e9");
    return static_cast<std::int64_t>(h.sec) * 1000000000LL + h.nanosec;
  };
  v.message = [&](const McapChannel& c, const McapMessage& m) {
    const auto it = tracks.find(c.id);
    if (it == tracks.end()) return;
    Track& tr = it->second;
    if (tr.type == ros2::Type::kNone) {  // /slung/log: JSON
      const std::string where = where_of(name, m);
      const auto row = nlohmann::json::parse(m.data.begin(), m.data.end(), nullptr, false);
      if (row.is_discarded() || !row.is_object())
        throw McapError(where + ": /slung/log message is not a JSON object");
      const auto n = [&](const char* k) { return number(row, k, where); };
      const auto v3 = [&](const char* a, const char* b, const char* cc) {
        return Vec3(n(a), n(b), n(cc));
      };
      slung_rows.push_back({n("t_s"), v3("roll_rad", "pitch_rad", "yaw_rad"),
                            v3("imu_f_x_mps2", "imu_f_y_mps2", "imu_f_z_mps2"),
                            v3("imu_w_x_radps", "imu_w_y_radps", "imu_w_z_radps"),
                            v3("p_n_m", "p_e_m", "p_d_m"), v3("v_n_mps", "v_e_mps", "v_d_mps"),
                            n("phi_L_rad"), n("theta_L_rad")});
      return;
    }
    // a ROS 2 message: one that does not decode is left out and counted (its channel may be
    // one slung does not use)
    try {
      if (tr.type == ros2::Type::kImu) {
        const ros2::Imu u = ros2::decode_imu(m.data, where_of(name, m));
        const Vec3 rpy = u.has_orientation ? rpy_of(u.qx, u.qy, u.qz, u.qw) : Vec3::Zero();
        tr.imu.push_back({stamp(u.header, m), flu_to_frd() * u.linear_acceleration,
                          flu_to_frd() * u.angular_velocity, rpy, u.has_orientation});
      } else {
        const ros2::Pose p = ros2::decode_pose(tr.type, m.data, where_of(name, m));
        const Vec3 rpy = p.has_orientation ? rpy_of(p.qx, p.qy, p.qz, p.qw) : Vec3::Zero();
        tr.poses.push_back({stamp(p.header, m), enu_to_ned() * p.position, rpy, p.has_orientation});
      }
    } catch (const McapError& e) {
      if (undecoded++ == 0) first_undecoded = e.what();
    }
  };
  const McapSummary summary = read_mcap(bytes, name, v, options);

  FlightSeries s;
  s.name = name;
  s.notes = summary.notes;
  if (summary.unknown_records > 0)
    s.notes.push_back(std::to_string(summary.unknown_records) +
                      " records of unknown opcodes skipped");
  if (!slung_rows.empty()) return slung_series(slung_rows, name);
  s.format = "MCAP (ROS 2 bag)";
  // the topics
  const auto find = [&](const std::string& topic, const char* role) -> Track* {
    for (std::uint16_t id : order)
      if (tracks[id].channel.topic == topic) return &tracks[id];
    throw McapError(name + ": no channel of a type slung reads on the " + role + " topic '" +
                    topic + "'");
  };
  Track *vehicle = nullptr, *imu = nullptr, *payload = nullptr;
  if (!want.payload.empty()) payload = find(want.payload, "payload");
  if (!want.vehicle.empty()) vehicle = find(want.vehicle, "vehicle");
  if (!want.imu.empty()) imu = find(want.imu, "IMU");
  for (std::uint16_t id : order) {
    Track& t = tracks[id];
    if (t.poses.empty() && t.imu.empty()) continue;  // a channel without messages
    if (t.type == ros2::Type::kImu) {
      if (!imu && want.imu.empty()) imu = &t;
      continue;
    }
    if (!ros2::is_pose(t.type) || &t == vehicle || &t == payload) continue;
    if (payload_like(t.channel.topic)) {
      if (!payload && want.payload.empty()) payload = &t;
    } else if (!vehicle && want.vehicle.empty() && t.type != ros2::Type::kPointStamped) {
      vehicle = &t;
    }
  }
  if (vehicle && !ros2::is_pose(vehicle->type))
    throw McapError(name + ": the vehicle topic '" + vehicle->channel.topic + "' is not a pose");
  if (imu && imu->type != ros2::Type::kImu)
    throw McapError(name + ": the IMU topic '" + imu->channel.topic + "' is not sensor_msgs/Imu");
  if (payload && !ros2::is_pose(payload->type))
    throw McapError(name + ": the payload topic '" + payload->channel.topic + "' is not a pose");
  if (!vehicle && !imu)
    throw McapError(name +
                    ": no vehicle pose (PoseStamped, PoseWithCovarianceStamped, TransformStamped, "
                    "Odometry) and no sensor_msgs/Imu channel in the bag");
  if (undecoded > 0)
    s.notes.push_back(std::to_string(undecoded) + " ROS 2 messages that do not decode left out (" +
                      first_undecoded + ")");
  if (log_time_stamps > 0)
    s.notes.push_back(std::to_string(log_time_stamps) +
                      " messages with a zero header stamp timed by their log time");
  s.notes.push_back(std::string("topics: vehicle ") +
                    (vehicle ? vehicle->channel.topic : "(none)") + ", IMU " +
                    (imu ? imu->channel.topic : "(none: the pseudo-IMU from the position)") +
                    ", payload " + (payload ? payload->channel.topic : "(none)"));
  // time zero: the first stamp of the topics read
  std::int64_t t0 = std::numeric_limits<std::int64_t>::max();
  for (const Track* t : {vehicle, imu, payload})
    if (t) {
      for (const PoseSample& p : t->poses) t0 = std::min(t0, p.ns);
      for (const ImuSample& u : t->imu) t0 = std::min(t0, u.ns);
    }
  const auto sec = [&](std::int64_t ns) { return 1e-9 * static_cast<double>(ns - t0); };
  bool vehicle_attitude = false;
  if (vehicle)
    for (const PoseSample& p : vehicle->poses) {
      if (p.has_rpy) {
        s.attitude.push_back({sec(p.ns), p.rpy});
        vehicle_attitude = true;
      }
      if (!imu) s.position_N.push_back({sec(p.ns), p.p});
    }
  if (imu) {
    for (const ImuSample& u : imu->imu) {
      s.imu.push_back({sec(u.ns), u.f, u.w, true});
      if (!vehicle_attitude && u.has_rpy) s.attitude.push_back({sec(u.ns), u.rpy});
    }
    if (!vehicle_attitude) s.notes.push_back("the attitude: the IMU's orientation");
  }
  if (payload && vehicle) {
    // the truth: the payload less the vehicle at its stamp, linear between the vehicle's
    // samples (0.5 s apart at most)
    std::vector<PoseSample> vp = vehicle->poses;
    std::stable_sort(vp.begin(), vp.end(),
                     [](const PoseSample& a, const PoseSample& b) { return a.ns < b.ns; });
    std::size_t missed = 0;
    for (const PoseSample& q : payload->poses) {
      const auto after = std::lower_bound(
          vp.begin(), vp.end(), q.ns, [](const PoseSample& a, std::int64_t t) { return a.ns < t; });
      Vec3 at;
      if (after != vp.end() && after->ns == q.ns) {
        at = after->p;
      } else if (after == vp.end() || after == vp.begin() ||
                 after->ns - (after - 1)->ns > 500000000LL) {
        ++missed;
        continue;
      } else {
        const PoseSample& a = *(after - 1);
        const double w = static_cast<double>(q.ns - a.ns) / static_cast<double>(after->ns - a.ns);
        at = (1.0 - w) * a.p + w * after->p;
      }
      s.payload.push_back({sec(q.ns), Vec3(q.p - at)});
    }
    if (missed > 0)
      s.notes.push_back(std::to_string(missed) +
                        " payload samples without vehicle poses within 0.5 s around them left out");
  }
  if (s.attitude.empty())
    throw McapError(name +
                    ": no attitude in the bag (a vehicle pose with an orientation, or an "
                    "Imu with one)");
  return s;
}

FlightLog flight_log_from_mcap(std::span<const std::uint8_t> bytes, const std::string& name,
                               const Ros2Topics& topics) {
  FlightSeries s = flight_series_from_mcap(bytes, name, topics);
  try {
    return assemble_flight_log(std::move(s));
  } catch (const McapError&) {
    throw;
  } catch (const LogError& e) {
    throw McapError(e.what());
  }
}

LogReader mcap_log_reader() {
  LogReader f;
  f.name = "MCAP (ROS 2 bag, slung's log.mcap)";
  f.extension = ".mcap";
  f.description =
      "a ROS 2 bag (CDR, ENU/FLU converted to NED/FRD): sensor_msgs/Imu as the IMU, the "
      "vehicle's PoseStamped, PoseWithCovarianceStamped, TransformStamped or Odometry (the "
      "attitude; the pseudo-IMU from its position without an IMU), a topic containing "
      "\"payload\" or \"load\" as the truth; or slung's log.mcap (/slung/log)";
  f.recognizes = [](std::span<const std::uint8_t> b) {
    const std::size_t n = std::min(b.size(), mcap::kMagicSize);
    return n >= 1 && std::memcmp(b.data(), mcap::kMagic, n) == 0;
  };
  f.read = [](std::span<const std::uint8_t> b, const std::string& name) {
    return flight_log_from_mcap(b, name);
  };
  return f;
}

}  // namespace slung::io
