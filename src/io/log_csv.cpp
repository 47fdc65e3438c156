#include "slung/io/log_csv.hpp"

#include <charconv>
#include <cstring>
#include <functional>
#include <stdexcept>

#include "slung/core/math.hpp"

namespace slung::io {
namespace {

struct Column {
  ColumnInfo info;
  std::function<double(const StepRecord&)> get;
};

// a column list being built: add(name, unit, description, value of a record)
struct ColumnList {
  std::vector<Column>& c;
  void operator()(std::string name, std::string unit, std::string desc,
                  std::function<double(const StepRecord&)> get) const {
    c.push_back({{std::move(name), std::move(unit), std::move(desc)}, std::move(get)});
  }
};
const char* const axes[3] = {"n", "e", "d"};
const char* const axis_words[3] = {"north", "east", "down"};

// the truth: time, the plant, the load, the reference and the command
void truth_columns(const ColumnList& add) {
  add("t_s", "s", "time t_k", [](const StepRecord& r) { return r.t; });
  for (int i = 0; i < 3; ++i)
    add(std::string("p_") + axes[i] + "_m", "m", std::string("UAV position p, ") + axis_words[i],
        [i](const StepRecord& r) { return r.plant.p_N(i); });
  for (int i = 0; i < 3; ++i)
    add(std::string("v_") + axes[i] + "_mps", "m/s",
        std::string("UAV velocity v, ") + axis_words[i],
        [i](const StepRecord& r) { return r.plant.v_N(i); });
  add("phi_L_rad", "rad", "load angle phi_L (about x; > 0 load west)",
      [](const StepRecord& r) { return r.load.phi; });
  add("theta_L_rad", "rad", "load angle theta_L (about y; > 0 load north)",
      [](const StepRecord& r) { return r.load.theta; });
  add("dphi_L_radps", "rad/s", "d(phi_L)/dt", [](const StepRecord& r) { return r.load.phi_dot; });
  add("dtheta_L_radps", "rad/s", "d(theta_L)/dt",
      [](const StepRecord& r) { return r.load.theta_dot; });
  add("swing_deg", "deg", "swing angle from the vertical, acos(n_z)",
      [](const StepRecord& r) { return swing_angle(r.plant) * kRadToDeg; });
  for (int i = 0; i < 3; ++i)
    add(std::string("r_") + axes[i] + "_m", "m",
        std::string("reference position r, ") + axis_words[i],
        [i](const StepRecord& r) { return r.reference.r(i); });
  for (int i = 0; i < 3; ++i)
    add(std::string("dr_") + axes[i] + "_mps", "m/s",
        std::string("reference velocity dr/dt, ") + axis_words[i],
        [i](const StepRecord& r) { return r.reference.dr(i); });
  for (int i = 0; i < 3; ++i)
    add(std::string("ddr_") + axes[i] + "_mps2", "m/s^2",
        std::string("reference acceleration, ") + axis_words[i],
        [i](const StepRecord& r) { return r.reference.ddr(i); });
  for (int i = 0; i < 3; ++i)
    add(std::string("r_nom_") + axes[i] + "_m", "m",
        std::string("nominal reference (reference model, before swing damping), ") + axis_words[i],
        [i](const StepRecord& r) { return r.nominal.r(i); });
  for (int i = 0; i < 3; ++i)
    add(std::string("dr_nom_") + axes[i] + "_mps", "m/s",
        std::string("nominal reference velocity, ") + axis_words[i],
        [i](const StepRecord& r) { return r.nominal.dr(i); });
  add("df_x_m", "m", "delayed-feedback offset x_r of eq. (63) (before the schedule)",
      [](const StepRecord& r) { return r.feedback_offset_N.x(); });
  add("df_y_m", "m", "delayed-feedback offset y_r of eq. (63) (before the schedule)",
      [](const StepRecord& r) { return r.feedback_offset_N.y(); });
  add("schedule_S", "-",
      "weight of xi_D in the reference: S(p_k) of eq. (68) with the schedule, 1 without, 0 "
      "without df",
      [](const StepRecord& r) { return r.schedule_gain; });
  for (int i = 0; i < 3; ++i)
    add(std::string("F_") + axes[i] + "_N", "N", std::string("control force F, ") + axis_words[i],
        [i](const StepRecord& r) { return r.control.force_N(i); });
  add("roll_sp_rad", "rad", "roll set-point phi_d (Appendix A)",
      [](const StepRecord& r) { return r.attitude.roll; });
  add("pitch_sp_rad", "rad", "pitch set-point theta_d",
      [](const StepRecord& r) { return r.attitude.pitch; });
  add("yaw_sp_rad", "rad", "yaw set-point psi_d",
      [](const StepRecord& r) { return r.attitude.yaw; });
  add("thrust_sp", "-", "normalized thrust set-point f in [0, 1]",
      [](const StepRecord& r) { return r.attitude.thrust; });
  for (int i = 0; i < 3; ++i)
    add(std::string("w_hat_") + axes[i] + "_N", "N",
        std::string("wind estimate w_hat, ") + axis_words[i],
        [i](const StepRecord& r) { return r.control.wind_estimate_N(i); });
  add("alpha4_radps", "rad/s", "controller state alpha_4 (tracks dphi_L)",
      [](const StepRecord& r) { return r.control.alpha45(0); });
  add("alpha5_radps", "rad/s", "controller state alpha_5 (tracks dtheta_L)",
      [](const StepRecord& r) { return r.control.alpha45(1); });
  for (int i = 0; i < 3; ++i)
    add(std::string("air_") + axes[i] + "_mps", "m/s",
        std::string("wind velocity (mean + gust), ") + axis_words[i],
        [i](const StepRecord& r) { return r.air_N(i); });
  for (int i = 0; i < 3; ++i)
    add(std::string("w_") + axes[i] + "_N", "N",
        std::string("true wind force on the UAV, ") + axis_words[i],
        [i](const StepRecord& r) { return r.wind_force_N(i); });
}

// what the controller measured
void measured_columns(const ColumnList& add) {
  for (int i = 0; i < 3; ++i)
    add(std::string("p_meas_") + axes[i] + "_m", "m",
        std::string("measured position (GNSS/INS), ") + axis_words[i],
        [i](const StepRecord& r) { return r.measured.p_N(i); });
  add("phi_L_meas_rad", "rad", "measured phi_L (encoder)",
      [](const StepRecord& r) { return r.measured.load.phi; });
  add("theta_L_meas_rad", "rad", "measured theta_L (encoder)",
      [](const StepRecord& r) { return r.measured.load.theta; });
  add("load_sensor_valid", "-", "1 while the load-angle encoders deliver, 0 during a dropout",
      [](const StepRecord& r) { return r.measured.load_valid ? 1.0 : 0.0; });
  const char* body[3] = {"x", "y", "z"};
  const char* body_words[3] = {"forward", "right", "down"};
  for (int i = 0; i < 3; ++i)
    add(std::string("imu_f_") + body[i] + "_mps2", "m/s^2",
        std::string("measured specific force (IMU), body ") + body_words[i] +
            " (sensors.imu; 0 without an IMU)",
        [i](const StepRecord& r) { return r.measured.specific_force_B(i); });
  for (int i = 0; i < 3; ++i)
    add(std::string("imu_w_") + body[i] + "_radps", "rad/s",
        std::string("measured body rate (gyro), about body ") + body[i],
        [i](const StepRecord& r) { return r.measured.rate_B(i); });
}

// the load the controller flew on, the estimator's view, the damping, the status
void estimate_columns(const ColumnList& add) {
  add("est_phi_L_rad", "rad",
      "phi_L the controller and the damping used: the swing estimator's (estimator.type imu, "
      "imu+encoders), the encoders' otherwise",
      [](const StepRecord& r) { return r.estimate.load.phi; });
  add("est_theta_L_rad", "rad", "theta_L the controller and the damping used",
      [](const StepRecord& r) { return r.estimate.load.theta; });
  add("est_phi_L_dot_radps", "rad/s", "dphi_L/dt the controller used",
      [](const StepRecord& r) { return r.estimate.load.phi_dot; });
  add("est_theta_L_dot_radps", "rad/s", "dtheta_L/dt the controller used",
      [](const StepRecord& r) { return r.estimate.load.theta_dot; });
  add("est_sigma_phi_L_rad", "rad", "1-sigma of the estimated phi_L (0 with encoders alone)",
      [](const StepRecord& r) { return r.estimate.sigma.x(); });
  add("est_sigma_theta_L_rad", "rad", "1-sigma of the estimated theta_L",
      [](const StepRecord& r) { return r.estimate.sigma.y(); });
  add("est_L_m", "m",
      "cable length the swing estimator holds (identified with estimator.identify; the "
      "configured one otherwise)",
      [](const StepRecord& r) { return r.estimate.length; });
  add("est_sigma_L_m", "m", "1-sigma of est_L_m (0 when not identified)",
      [](const StepRecord& r) { return r.estimate.length_sigma; });
  add("est_m_L_kg", "kg", "payload mass the swing estimator holds",
      [](const StepRecord& r) { return r.estimate.load_mass; });
  add("est_sigma_m_L_kg", "kg", "1-sigma of est_m_L_kg (0 when not identified)",
      [](const StepRecord& r) { return r.estimate.load_mass_sigma; });
  add("est_identify_s", "s",
      "seconds of swing the cable and the payload were identified from so far (the "
      "identifier's swing above estimator.identify_amplitude)",
      [](const StepRecord& r) { return r.estimate.identify_time; });
  add("damping_held", "-",
      "1 while estimator.identify_first holds the damping off to identify the cable, 0 "
      "otherwise",
      [](const StepRecord& r) { return r.estimate.damping_held ? 1.0 : 0.0; });
  add("damping_L_m", "m",
      "cable length the input shaper and the delayed feedback are tuned for now (retuned to "
      "est_L_m with estimator.retune_damping)",
      [](const StepRecord& r) { return r.estimate.tuning_length; });
  for (int i = 0; i < 3; ++i)
    add(std::string("F_applied_") + axes[i] + "_N", "N",
        std::string("force the plant receives (F, or the thrust of the attitude loop), ") +
            axis_words[i],
        [i](const StepRecord& r) { return r.applied_force_N(i); });
  add("roll_rad", "rad", "actual roll (attitude loop; the set-point otherwise)",
      [](const StepRecord& r) { return r.attitude_rpy.x(); });
  add("pitch_rad", "rad", "actual pitch", [](const StepRecord& r) { return r.attitude_rpy.y(); });
  add("yaw_rad", "rad", "actual yaw", [](const StepRecord& r) { return r.attitude_rpy.z(); });
  add("waypoint", "-", "index of the active waypoint (0-based)",
      [](const StepRecord& r) { return static_cast<double>(r.waypoint_index); });
  add("status", "-",
      "controller status: 0 ok, 1 force_limited, 2 invalid_input, 3 invalid_time_step, 4 "
      "numerical_failure",
      [](const StepRecord& r) { return static_cast<double>(r.control.status); });
}

const std::vector<Column>& columns() {
  static const std::vector<Column> cols = [] {
    std::vector<Column> c;
    const ColumnList add{c};
    truth_columns(add);
    measured_columns(add);
    estimate_columns(add);
    return c;
  }();
  return cols;
}

}  // namespace

const std::vector<ColumnInfo>& log_columns() {
  static const std::vector<ColumnInfo> infos = [] {
    std::vector<ColumnInfo> out;
    for (const auto& c : columns()) out.push_back(c.info);
    return out;
  }();
  return infos;
}

void log_values(const StepRecord& record, std::vector<double>& out) {
  for (const auto& c : columns()) out.push_back(c.get(record));
}

CsvLogWriter::CsvLogWriter(const std::filesystem::path& file) : file_(file) {
  buffer_.reserve(1 << 16);
  for (std::size_t i = 0; i < columns().size(); ++i) {
    if (i) buffer_ += ',';
    buffer_ += columns()[i].info.name;
  }
  buffer_ += '\n';
}

CsvLogWriter::~CsvLogWriter() = default;

void CsvLogWriter::write(const StepRecord& record) {
  char buf[32];
  const auto& cols = columns();
  for (std::size_t i = 0; i < cols.size(); ++i) {
    if (i) buffer_ += ',';
    const auto res = std::to_chars(buf, buf + sizeof buf, cols[i].get(record));
    buffer_.append(buf, res.ptr);
  }
  buffer_ += '\n';
  if (buffer_.size() > (1 << 16) - 1024) {
    file_.write(buffer_);
    buffer_.clear();
  }
}

void CsvLogWriter::close() {
  if (!open_) return;
  open_ = false;
  file_.write(buffer_);
  buffer_.clear();
  file_.commit();
}

}  // namespace slung::io
