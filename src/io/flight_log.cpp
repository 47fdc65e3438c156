#include "slung/io/flight_log.hpp"

#include <algorithm>
#include <cmath>
#include <numbers>
#include <stdexcept>

#include "slung/io/mapped_file.hpp"
#include "slung/model/attitude.hpp"

namespace slung::io {

namespace {

constexpr double kDeg = std::numbers::pi / 180.0;
constexpr double kMostApart = 0.5;  // [s] interpolate only between samples this close

struct Column {
  const DataFlashMessages* m = nullptr;
  int i = -1;
  double at(std::size_t row) const { return m->rows[row][static_cast<std::size_t>(i)]; }
};

Column column(const DataFlashLog& log, const std::string& type, const std::string& name) {
  const auto it = log.messages.find(type);
  if (it == log.messages.end()) return {};
  return Column{&it->second, it->second.column(name)};
}

Column need(const DataFlashLog& log, const std::string& type, const std::string& name) {
  const Column c = column(log, type, name);
  if (!c.m || c.i < 0)
    throw DataFlashError(log.name + ": no " + type + "." + name +
                         " in the log (the swing estimator needs IMU and ATT)");
  return c;
}

double wrap(double a) { return std::remainder(a, 2.0 * std::numbers::pi); }

}  // namespace

LoadAngles load_angles_of(const Vec3& r) {
  PlantState s;
  const double n = r.norm();
  s.n_N = n > 0.0 ? Vec3(r / n) : Vec3::UnitZ();
  return load_angles(s);
}

bool payload_at(const std::vector<RecordedPayload>& p, double t, Vec3& r) {
  const auto it = std::lower_bound(p.begin(), p.end(), t,
                                   [](const RecordedPayload& a, double x) { return a.t < x; });
  if (it == p.end() || it == p.begin()) {
    if (it != p.end() && it->t == t) {
      r = it->relative_N;
      return true;
    }
    return false;
  }
  const RecordedPayload& b = *it;
  const RecordedPayload& a = *(it - 1);
  if (b.t - a.t > kMostApart || !(b.t > a.t)) return false;
  const double w = (t - a.t) / (b.t - a.t);
  r = (1.0 - w) * a.relative_N + w * b.relative_N;
  return true;
}

FlightLog flight_log_from_dataflash(const DataFlashLog& log) {
  FlightLog out;
  out.name = log.name;
  out.format = "ArduPilot DataFlash";
  out.notes = log.notes;
  // the attitude, by time
  const Column at = need(log, "ATT", "TimeUS"), roll = need(log, "ATT", "Roll"),
               pitch = need(log, "ATT", "Pitch"), yaw = need(log, "ATT", "Yaw");
  struct Att {
    double t;
    Vec3 rpy;
  };
  std::vector<Att> att;
  for (std::size_t k = 0; k < at.m->rows.size(); ++k) {
    const Att a{at.at(k) * 1e-6, Vec3(roll.at(k), pitch.at(k), yaw.at(k)) * kDeg};
    if (!std::isfinite(a.t) || !a.rpy.allFinite()) continue;
    if (!att.empty() && !(a.t > att.back().t)) continue;  // repeated or back: the first kept
    att.push_back(a);
  }
  const Column it = need(log, "IMU", "TimeUS"), ax = need(log, "IMU", "AccX"),
               ay = need(log, "IMU", "AccY"), az = need(log, "IMU", "AccZ");
  const Column instance = column(log, "IMU", "I");
  const Column gx = column(log, "IMU", "GyrX"), gy = column(log, "IMU", "GyrY"),
               gz = column(log, "IMU", "GyrZ");
  const bool gyro = gx.i >= 0 && gy.i >= 0 && gz.i >= 0;
  // with the gyro: the attitude of the last ATT sample at or before each IMU sample, turned
  // on by the gyro's rates since (trapezoidal between IMU samples; the logged ATT comes
  // slower than the IMU, and between its samples the attitude turns fastest where the swing
  // is pulled hardest); without it, linear between the ATT samples around it
  std::size_t from = att.size();  // the ATT sample the propagation started at
  Eigen::Quaterniond q = Eigen::Quaterniond::Identity();
  double tq = 0.0;
  Vec3 w_last = Vec3::Zero();
  for (std::size_t k = 0; k < it.m->rows.size(); ++k) {
    if (instance.m && instance.i >= 0 && instance.at(k) != 0.0) continue;  // the first IMU
    RecordedImu s;
    s.t = it.at(k) * 1e-6;
    s.specific_force_B = Vec3(ax.at(k), ay.at(k), az.at(k));
    const auto after = std::upper_bound(att.begin(), att.end(), s.t,
                                        [](double x, const Att& a) { return x < a.t; });
    // after: the first ATT sample later than s.t; after - 1: the last at or before it
    // no ATT sample at or within kMostApart before it: left out (the gyro is not trusted
    // alone for longer)
    if (after == att.begin() || s.t - (after - 1)->t > kMostApart) {
      ++out.imu_without_attitude;
      continue;
    }
    const Att& a = *(after - 1);
    const Vec3 w = gyro ? Vec3(gx.at(k), gy.at(k), gz.at(k)) : Vec3::Zero();
    if (gyro && w.allFinite()) {
      const std::size_t ia = static_cast<std::size_t>(after - 1 - att.begin());
      if (ia != from) {  // a new ATT sample: start from it
        from = ia;
        q = quaternion_zyx(a.rpy.x(), a.rpy.y(), a.rpy.z());
        tq = a.t;
        w_last = w;
      }
      const double h = s.t - tq;
      if (h > 0.0) {  // (within kMostApart: tq is at or after the ATT sample)
        const Vec3 turn = 0.5 * (w_last + w) * h;  // body axes
        q = (q * quaternion_of(turn)).normalized();
        tq = s.t;
      }
      w_last = w;
      s.attitude_rpy = euler_zyx(q);
    } else if (after == att.end() || a.t == s.t) {
      s.attitude_rpy = a.rpy;
    } else {
      const Att& b = *after;
      if (b.t - a.t > kMostApart) {
        ++out.imu_without_attitude;
        continue;
      }
      const double wt = (s.t - a.t) / (b.t - a.t);
      Vec3 d = b.rpy - a.rpy;
      d.z() = wrap(d.z());
      s.attitude_rpy = a.rpy + wt * d;
      s.attitude_rpy.z() = wrap(s.attitude_rpy.z());
    }
    out.imu.push_back(s);
  }
  // the vehicle's velocity (XKF1, the first EKF core: VN, VE, VD), linear between its samples
  const Column kt = column(log, "XKF1", "TimeUS"), kc = column(log, "XKF1", "C"),
               vn = column(log, "XKF1", "VN"), ve = column(log, "XKF1", "VE"),
               vd = column(log, "XKF1", "VD");
  if (kt.m && kt.i >= 0 && vn.i >= 0 && ve.i >= 0 && vd.i >= 0) {
    std::vector<RecordedPayload> v;  // (t, v_N): the same interpolation as the truth's
    for (std::size_t k = 0; k < kt.m->rows.size(); ++k) {
      if (kc.i >= 0 && kc.at(k) != 0.0) continue;
      const RecordedPayload x{kt.at(k) * 1e-6, Vec3(vn.at(k), ve.at(k), vd.at(k))};
      if (!std::isfinite(x.t) || !x.relative_N.allFinite()) continue;
      if (!v.empty() && !(x.t > v.back().t)) continue;
      v.push_back(x);
    }
    for (RecordedImu& s : out.imu) s.has_velocity = payload_at(v, s.t, s.v_N);
  }
  if (out.imu_without_attitude > 0)
    out.notes.push_back(std::to_string(out.imu_without_attitude) +
                        " IMU samples without an ATT sample within 0.5 s before them left out");
  // SITL's slung payload: the truth
  const Column pt = column(log, "SLUP", "TimeUS"), pn = column(log, "SLUP", "PN"),
               pe = column(log, "SLUP", "PE"), pd = column(log, "SLUP", "PD");
  if (pt.m && pt.i >= 0 && pn.i >= 0 && pe.i >= 0 && pd.i >= 0) {
    for (std::size_t k = 0; k < pt.m->rows.size(); ++k) {
      RecordedPayload p{pt.at(k) * 1e-6, Vec3(pn.at(k), pe.at(k), pd.at(k))};
      if (!std::isfinite(p.t) || !p.relative_N.allFinite() || !(p.relative_N.norm() > 0.0))
        continue;
      if (!out.payload.empty() && !(p.t > out.payload.back().t)) continue;
      out.payload.push_back(p);
    }
  }
  const auto parm = log.messages.find("PARM");
  if (parm != log.messages.end()) {
    const int v = parm->second.column("Value");
    const auto names = parm->second.text.find("Name");
    if (v >= 0 && names != parm->second.text.end())
      for (std::size_t k = 0; k < parm->second.rows.size() && k < names->second.size(); ++k)
        out.parameters[names->second[k]] = parm->second.rows[k][static_cast<std::size_t>(v)];
  }
  if (out.imu.empty())
    throw DataFlashError(log.name + ": no IMU sample with its attitude in the log");
  return out;
}

FlightLog read_flight_log(const std::string& path) {
  const MappedFile file(path);
  const std::span<const std::uint8_t> bytes = file.bytes();
  if (bytes.size() >= 2 && bytes[0] == 0xA3 && bytes[1] == 0x95)
    return flight_log_from_dataflash(
        parse_dataflash(bytes, path, {"IMU", "ATT", "XKF1", "SLUP", "PARM"}));
  throw std::runtime_error(path +
                           ": not a log slung reads (ArduPilot DataFlash .bin starts with "
                           "0xA3 0x95)");
}

}  // namespace slung::io
