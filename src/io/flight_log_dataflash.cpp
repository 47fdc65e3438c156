// The DataFlash part of the log-format role: the series of an ArduPilot .bin log.
#include <cmath>
#include <numbers>

#include "slung/io/flight_log.hpp"

namespace slung::io {

namespace {

constexpr double kDeg = std::numbers::pi / 180.0;

struct Column {
  const DataFlashMessages* m = nullptr;
  int i = -1;
  bool ok() const { return m && i >= 0; }
  double at(std::size_t row) const { return m->rows[row][static_cast<std::size_t>(i)]; }
};

Column column(const DataFlashLog& log, const std::string& type, const std::string& name) {
  const auto it = log.messages.find(type);
  if (it == log.messages.end()) return {};
  return Column{&it->second, it->second.column(name)};
}

Column need(const DataFlashLog& log, const std::string& type, const std::string& name) {
  const Column c = column(log, type, name);
  if (!c.ok())
    throw DataFlashError(log.name + ": no " + type + "." + name +
                         " in the log (the swing estimator needs IMU and ATT)");
  return c;
}

}  // namespace

FlightLog flight_log_from_dataflash(const DataFlashLog& log) {
  FlightSeries s;
  s.name = log.name;
  s.format = "ArduPilot DataFlash";
  s.notes = log.notes;
  // the attitude (ATT: Roll, Pitch, Yaw in degrees)
  const Column at = need(log, "ATT", "TimeUS"), roll = need(log, "ATT", "Roll"),
               pitch = need(log, "ATT", "Pitch"), yaw = need(log, "ATT", "Yaw");
  for (std::size_t k = 0; k < at.m->rows.size(); ++k)
    s.attitude.push_back({at.at(k) * 1e-6, Vec3(roll.at(k), pitch.at(k), yaw.at(k)) * kDeg});
  // the first IMU (IMU, I = 0): the specific force and, where logged, the gyro
  const Column it = need(log, "IMU", "TimeUS"), ax = need(log, "IMU", "AccX"),
               ay = need(log, "IMU", "AccY"), az = need(log, "IMU", "AccZ");
  const Column instance = column(log, "IMU", "I");
  const Column gx = column(log, "IMU", "GyrX"), gy = column(log, "IMU", "GyrY"),
               gz = column(log, "IMU", "GyrZ");
  const bool gyro = gx.ok() && gy.ok() && gz.ok();
  for (std::size_t k = 0; k < it.m->rows.size(); ++k) {
    if (instance.ok() && instance.at(k) != 0.0) continue;
    LoggedImu u;
    u.t = it.at(k) * 1e-6;
    u.specific_force_B = Vec3(ax.at(k), ay.at(k), az.at(k));
    if (gyro) u.rate_B = Vec3(gx.at(k), gy.at(k), gz.at(k));
    u.has_rate = gyro && u.rate_B.allFinite();
    s.imu.push_back(u);
  }
  // the vehicle's velocity (XKF1, the first EKF core: VN, VE, VD)
  const Column kt = column(log, "XKF1", "TimeUS"), kc = column(log, "XKF1", "C"),
               vn = column(log, "XKF1", "VN"), ve = column(log, "XKF1", "VE"),
               vd = column(log, "XKF1", "VD");
  if (kt.ok() && vn.ok() && ve.ok() && vd.ok())
    for (std::size_t k = 0; k < kt.m->rows.size(); ++k) {
      if (kc.ok() && kc.at(k) != 0.0) continue;
      s.velocity_N.push_back({kt.at(k) * 1e-6, Vec3(vn.at(k), ve.at(k), vd.at(k))});
    }
  // the commanded thrust (CTUN.ThO, the throttle out [0, 1])
  const Column ct = column(log, "CTUN", "TimeUS"), tho = column(log, "CTUN", "ThO");
  if (ct.ok() && tho.ok())
    for (std::size_t k = 0; k < ct.m->rows.size(); ++k)
      s.thrust.push_back({ct.at(k) * 1e-6, Vec3(tho.at(k), 0.0, 0.0)});
  // SITL's slung payload: the truth (SLUP: PN, PE, PD relative to the vehicle)
  const Column pt = column(log, "SLUP", "TimeUS"), pn = column(log, "SLUP", "PN"),
               pe = column(log, "SLUP", "PE"), pd = column(log, "SLUP", "PD");
  if (pt.ok() && pn.ok() && pe.ok() && pd.ok())
    for (std::size_t k = 0; k < pt.m->rows.size(); ++k)
      s.payload.push_back({pt.at(k) * 1e-6, Vec3(pn.at(k), pe.at(k), pd.at(k))});
  const auto parm = log.messages.find("PARM");
  if (parm != log.messages.end()) {
    const int v = parm->second.column("Value");
    const auto names = parm->second.text.find("Name");
    if (v >= 0 && names != parm->second.text.end())
      for (std::size_t k = 0; k < parm->second.rows.size() && k < names->second.size(); ++k)
        s.parameters[names->second[k]] = parm->second.rows[k][static_cast<std::size_t>(v)];
  }
  try {
    return assemble_flight_log(std::move(s));
  } catch (const LogError& e) {
    throw DataFlashError(e.what());
  }
}

LogReader dataflash_log_reader() {
  LogReader f;
  f.name = "ArduPilot DataFlash";
  f.extension = ".bin";
  f.description =
      "the first IMU's specific force and gyro (IMU, I = 0), the attitude (ATT), the velocity "
      "of the first EKF core (XKF1), the throttle out (CTUN ThO), SITL's slung payload as the "
      "truth (SLUP), the parameters (PARM)";
  f.recognizes = [](std::span<const std::uint8_t> b) {
    return b.size() >= 2 && b[0] == 0xA3 && b[1] == 0x95;
  };
  f.read = [](std::span<const std::uint8_t> b, const std::string& name) {
    return flight_log_from_dataflash(
        parse_dataflash(b, name, {"IMU", "ATT", "XKF1", "CTUN", "SLUP", "PARM"}));
  };
  return f;
}

}  // namespace slung::io
