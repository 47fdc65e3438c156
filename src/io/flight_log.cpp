#include "slung/io/flight_log.hpp"

#include <algorithm>
#include <cmath>
#include <numbers>
#include <stdexcept>

#include "slung/io/mapped_file.hpp"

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
  for (std::size_t k = 0; k < it.m->rows.size(); ++k) {
    if (instance.m && instance.i >= 0 && instance.at(k) != 0.0) continue;  // the first IMU
    RecordedImu s;
    s.t = it.at(k) * 1e-6;
    s.specific_force_B = Vec3(ax.at(k), ay.at(k), az.at(k));
    const auto after = std::lower_bound(att.begin(), att.end(), s.t,
                                        [](const Att& a, double x) { return a.t < x; });
    if (after == att.end() || after == att.begin()) {
      if (after != att.end() && after->t == s.t) {
        s.attitude_rpy = after->rpy;
      } else {
        ++out.imu_without_attitude;
        continue;
      }
    } else {
      const Att& b = *after;
      const Att& a = *(after - 1);
      if (b.t - a.t > kMostApart) {
        ++out.imu_without_attitude;
        continue;
      }
      const double w = (s.t - a.t) / (b.t - a.t);
      Vec3 d = b.rpy - a.rpy;
      d.z() = wrap(d.z());
      s.attitude_rpy = a.rpy + w * d;
      s.attitude_rpy.z() = wrap(s.attitude_rpy.z());
    }
    out.imu.push_back(s);
  }
  if (out.imu_without_attitude > 0)
    out.notes.push_back(std::to_string(out.imu_without_attitude) +
                        " IMU samples without an ATT sample within 0.5 s around them left out");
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
    return flight_log_from_dataflash(parse_dataflash(bytes, path, {"IMU", "ATT", "SLUP", "PARM"}));
  throw std::runtime_error(path +
                           ": not a log slung reads (ArduPilot DataFlash .bin starts with "
                           "0xA3 0x95)");
}

}  // namespace slung::io
