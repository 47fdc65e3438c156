#pragma once
// A recorded flight in the form the swing estimator reads (estimation/log_estimate.hpp),
// from the log formats slung reads: ArduPilot DataFlash (.bin; io/dataflash.hpp). From a
// DataFlash log: the first IMU's samples (IMU, I = 0: AccX/Y/Z, the specific force in body
// FRD axes), each with the attitude it is resolved in: the last ATT sample's (Roll, Pitch,
// Yaw) turned on by the IMU's gyro (GyrX/Y/Z) since, or without the gyro linear between the
// ATT samples around it (yaw across the wrap); a sample with no ATT within 0.5 s before it
// is left out and counted; the vehicle's velocity at each (XKF1 VN, VE, VD of the first EKF
// core, linear between its samples). Where SITL's slung payload logged its truth (SLUP: the
// payload relative to the vehicle, NED), the load angles it gives. The parameters (PARM).

#include <cstddef>
#include <map>
#include <string>
#include <vector>

#include "slung/estimation/log_estimate.hpp"
#include "slung/io/dataflash.hpp"
#include "slung/model/plant.hpp"

namespace slung::io {

/// The load as a log's truth shows it: the payload relative to the vehicle.
struct RecordedPayload {
  double t = 0.0;                  ///< [s]
  Vec3 relative_N = Vec3::Zero();  ///< payload - vehicle [m], NED
};

struct FlightLog {
  std::string name;    ///< the file
  std::string format;  ///< "ArduPilot DataFlash"
  std::vector<RecordedImu> imu;
  std::vector<RecordedPayload> payload;  ///< the load's truth, where the log has one
  /// the truth holds the payload's position (false: only the cable's direction, unit length)
  bool payload_has_length = true;
  std::map<std::string, double> parameters;
  std::size_t imu_without_attitude = 0;  ///< IMU samples left out (no ATT around them)
  std::vector<std::string> notes;        ///< what the reader skipped or left out
};

/// The flight in a parsed DataFlash log; DataFlashError if it has no IMU or no ATT messages.
FlightLog flight_log_from_dataflash(const DataFlashLog& log);

/// Read a flight log file (DataFlash, by its first bytes). Throws DataFlashError naming the
/// file (a malformed log), std::runtime_error (unreadable, or a format slung does not read).
FlightLog read_flight_log(const std::string& path);

/// The load angles of a payload position relative to the vehicle (NED).
LoadAngles load_angles_of(const Vec3& relative_N);

/// The truth at time t [s], linear between the samples around it (false: none within
/// 0.5 s on both sides).
bool payload_at(const std::vector<RecordedPayload>& payload, double t, Vec3& relative_N);

}  // namespace slung::io
