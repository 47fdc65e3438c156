#pragma once
// The load's swing from the UAV's own measurements, without a payload sensor: an extended
// Kalman filter on the cable direction, driven and corrected by the autopilot's IMU.
//
// State x = (n_x, n_y, u_x, u_y, b_x, b_y, L, mu): the horizontal components of the cable's
// unit vector n (UAV to load, NED), their rates u = d(n_h)/dt, a slowly varying disturbance
// b (the wind's force on the UAV per unit mass and the accelerometer's bias, NED
// horizontal, m/s^2), the cable length L [m] and the mass ratio mu = m_L / m_c. L and mu are
// constants the filter identifies when `identify` is on (from the swing's frequency and the
// cable's pull during manoeuvres); otherwise their covariance is zero and they stay as
// configured.
//
// Process (the pendulum of eqs. (12)-(19) under a moving suspension point, point mass on a
// rigid cable): with s = g e_z - a_p = -f_N the measured specific force turned into NED
// (f_N = R_NB f_B),  d2n/dt2 = (1/L) (I - n n^T) s - |dn/dt|^2 n,  n_z = sqrt(1 - |n_h|^2).
// Measurement: the accelerometer's body x and y axes read the cable's pull and the wind
// but not the thrust (along body z):  z = [R_NB^T (T n / m_c + b)]_{x,y},  with the
// tension T = m_L (n . s + L |dn/dt|^2) = m_c mu (n . s + L |dn/dt|^2). docs/estimation.md has the
// derivation and what can and cannot be observed.
//
// A step never allocates, never throws, and never returns a non-finite estimate: an input
// that is not finite is skipped (the estimate predicted on), a state that would leave the
// admissible set (the unit disc, the parameters' range) is brought back to its edge, and a
// step that loses its numbers starts the swing again, hanging: never held at an edge.

#include <limits>
#include <string>

#include "slung/core/loop_state.hpp"
#include "slung/core/types.hpp"
#include "slung/estimation/measurement.hpp"

namespace slung {

struct SwingEstimatorParams {
  double load_length = 4.2;   ///< L the estimator believes [m]
  double load_mass = 0.25;    ///< m_L [kg]
  double vehicle_mass = 2.5;  ///< m_c [kg]
  double gravity = 9.81;      ///< [m/s^2]
  /// 1-sigma of the accelerometer per sample [m/s^2] (R). 0.2: real IMUs as logged read
  /// 0.08-0.26 (vibration, the pseudo-IMU of motion capture); a simulated IMU's own noise is
  /// set in its scenario (the flight scenarios: 0.05, as their sensors.imu.accel_noise)
  double accel_noise = 0.2;
  /// Adapt the accelerometer's noise to the innovations (covariance matching): its variance
  /// follows mean(y_i^2) - mean((H P H')_ii) through a first-order filter of adaptive_time,
  /// held in [kMinAdaptiveNoise, kMaxAdaptiveNoise]^2, starting from accel_noise; a restart
  /// keeps it. Off: accel_noise as set.
  bool adaptive_noise = false;
  double adaptive_time = 10.0;  ///< [s] (> 0)
  double swing_noise = 0.05;    ///< process noise on d(u)/dt [1/s^2 / sqrt(Hz)] (unmodelled)
  /// random walk of b [m/s^2 / sqrt(s)]: gusts move the UAV's drag this fast (Dryden W20 =
  /// 5 m/s on 0.1 m^2 of drag area; docs/estimation.md)
  double bias_walk = 0.15;
  double initial_angle = 0.02;  ///< 1-sigma of the initial n_h [-] (about 1 deg: at rest, hanging)
  double initial_rate = 0.05;   ///< 1-sigma of the initial u [1/s]
  double initial_bias = 2.0;  ///< 1-sigma of the initial b [m/s^2] (a wind force of 5 N on 2.5 kg)
  /// identify the cable length and the payload mass online (states L and mu)
  bool identify = false;
  double initial_length_spread = 0.25;  ///< 1-sigma of the initial L, a fraction of load_length
  double initial_mass_spread = 0.5;     ///< 1-sigma of the initial m_L, a fraction of load_mass
  /// random walk of L and mu, a fraction of their initial value per sqrt(s): keeps the
  /// filter open to a change (a load picked up) and its variance from collapsing
  double parameter_walk = 0.002;
  /// the range the identified values are held in, as a fraction of the configured ones
  double min_fraction = 0.5;
  double max_fraction = 2.0;
  /// correct with the accelerometer's body z and the commanded thrust (update()'s thrust)
  bool use_thrust = true;
  /// 1-sigma of body z against thrust / m_c [m/s^2]: vertical gusts on the UAV, the motors'
  /// lag, the thrust map's error
  double thrust_noise = 0.1;
  /// What body z against the thrust cannot tell from the payload's weight, added to the
  /// reported spread of the mass (load_mass_sigma()): the thrust map's error (1-sigma, a
  /// fraction of the hover thrust) and the accelerometer's z bias (1-sigma [m/s^2])
  double thrust_map_error = 0.01;
  double accel_bias = 0.05;
  /// The drag the filter models (0 = none): the UAV's and the load's Cd A [m^2] and the air
  /// density [kg/m^3]. With both areas the filter reads the air's velocity from the UAV's
  /// own drag (b, against its velocity) and puts the load's drag into the pendulum, which
  /// makes the steady deflection in the wind observable (docs/estimation.md).
  double drag_area = 0.0;
  double load_drag_area = 0.0;
  double air_density = 1.225;
};

/// The vertical channel of an INS: the accelerometer's bias along the vertical from the
/// GNSS/INS velocity. State (v_z, b): v_z' = f_N,z + g - b, b a slow random walk; the
/// measured v_z corrects both. What the payload's weight from the static tension needs:
/// a bias of 0.05 m/s^2 reads as 0.013 kg on a 2.5 kg UAV.
class VerticalBiasEstimator {
 public:
  /// velocity_noise: the GNSS/INS velocity's 1-sigma [m/s]; bias_walk [m/s^2/sqrt(s)];
  /// initial_bias: the bias's 1-sigma at the start [m/s^2].
  VerticalBiasEstimator(double velocity_noise = 0.05, double bias_walk = 0.002,
                        double initial_bias = 0.1);
  void reset(double v_z = 0.0);
  /// One step: the measured vertical specific force in NED (f_N,z, about -g at rest) held
  /// over dt, then the measured vertical velocity v_z [m/s]. Non-finite input is skipped.
  void update(double f_Nz, double v_z, double gravity, double dt);
  double bias() const { return x_(1); }
  double bias_sigma() const { return std::sqrt(std::max(P_(1, 1), 0.0)); }

 private:
  double r_, q_, initial_;
  Vec2 x_ = Vec2::Zero();
  Mat2 P_ = Mat2::Identity();
  bool started_ = false;
};

inline constexpr int kSwingStates = 8;
using SwingState = Eigen::Matrix<double, kSwingStates, 1>;
using SwingCovariance = Eigen::Matrix<double, kSwingStates, kSwingStates>;

/// "" if the filter can fly on these parameters, else what is wrong (the first field).
std::string check(const SwingEstimatorParams& params);

class SwingEstimator {
 public:
  /// Samples that contradict the estimate for this long [s] start the swing again.
  static constexpr double kRestartAfter = 0.5;
  /// The range adaptive_noise holds the accelerometer's 1-sigma in [m/s^2].
  static constexpr double kMinAdaptiveNoise = 0.005, kMaxAdaptiveNoise = 5.0;

  /// std::invalid_argument if check(params) fails.
  explicit SwingEstimator(const SwingEstimatorParams& params);
  /// Start hanging straight and still (or at the given angles), with the initial spread.
  void reset(const LoadAngles& initial = {});
  /// One step of dt [s] with the IMU's specific force and the attitude (roll, pitch, yaw)
  /// it is resolved in: predict, then correct with its body x/y axes. With the thrust the
  /// autopilot was commanded over the step [N] (finite and > 0) and use_thrust, body z too:
  /// it reads the thrust less the cable's pull, which makes the payload mass observable at
  /// hover (the static tension).
  void update(const Vec3& specific_force_B, const Vec3& attitude_rpy, double dt,
              double thrust = 0.0);
  /// Believe another cable length [m] and payload mass [kg] from now on (the identified
  /// ones, once trusted), with no spread on them; the swing's state is kept.
  void set_model(double length, double load_mass);
  /// Hold the cable length and payload mass (their gain zeroed, a Schmidt "consider"
  /// correction) while true; they are identified only while false and params.identify.
  void hold_parameters(bool held) { held_ = held; }
  bool parameters_held() const { return held_ || !p_.identify; }
  /// A step without a new IMU sample: the prediction on the last one (held), no correction.
  void predict(const Vec3& specific_force_B, const Vec3& attitude_rpy, double dt);
  /// The accelerometer's vertical bias [m/s^2] and its 1-sigma, as the vertical channel
  /// (VerticalBiasEstimator) knows it: the static tension then reads the weight without it,
  /// and the mass's spread carries this sigma in place of params.accel_bias.
  void set_vertical_bias(double bias, double sigma);
  /// The UAV's velocity (GNSS/INS) [m/s, NED] as of this step, before update() or
  /// predict(). With drag modelled (drag_area), the change since the last one moves the
  /// UAV's drag b as a steady wind would: b = k_U |w - v| (w - v) / m_c, so that a
  /// manoeuvre's change of drag is predicted, not left to b's random walk (where it leaked
  /// into L). A non-finite velocity forgets the last one (and any change not yet applied).
  void set_velocity(const Vec3& v_N);
  /// Fuse a measurement of the load angles (encoders) of 1-sigma noise [rad], after
  /// update(): a correction of n_h. A non-finite angle is skipped.
  void correct_angles(const LoadAngles& measured, double noise);

  /// phi_L, theta_L and their rates from the estimate.
  LoadAngles angles() const;
  const SwingState& state() const { return x_; }
  /// n_h, u and b, and the last velocity with its change not yet applied (the cable and
  /// payload are parameters here, held by the loop analysis), and the covariance the loop
  /// analysis holds (core/loop_state.hpp).
  void visit_state(StateVisitor& v) {
    Eigen::Matrix<double, 6, 1> swing = x_.head<6>();
    v("swing", swing);
    if (v.writes()) x_.head<6>() = swing;
    if (velocity_known_) {  // only a filter given the velocity (set_velocity()) carries it
      v("velocity", velocity_);
      v("velocity_change", velocity_change_);
    }
    v("covariance", P_, StateKind::kHeld);
  }
  const SwingCovariance& covariance() const { return P_; }
  /// The last step's prediction, before its correction: the mean, its covariance and the
  /// Jacobian of the step (what a fixed-interval smoother runs back through).
  const SwingState& predicted_state() const { return x_pred_; }
  const SwingCovariance& predicted_covariance() const { return P_pred_; }
  const SwingCovariance& step_jacobian() const { return F_; }
  /// angles() and angle_sigma() of any state and covariance.
  static LoadAngles angles_of(const SwingState& x);
  static Vec2 angle_sigma_of(const SwingState& x, const SwingCovariance& P);
  /// 1-sigma of phi_L and theta_L [rad] (from P, to first order).
  Vec2 angle_sigma() const;
  /// The cable length [m] and payload mass [kg] the filter holds (the configured ones
  /// unless it identifies them), and their 1-sigma.
  double length() const { return x_(6); }
  double load_mass() const { return x_(7) * p_.vehicle_mass; }
  double length_sigma() const;
  double load_mass_sigma() const;
  const SwingEstimatorParams& params() const { return p_; }
  /// The accelerometer's 1-sigma the filter uses now [m/s^2]: accel_noise, or as adapted.
  double accel_sigma() const { return p_.adaptive_noise ? std::sqrt(noise_var_) : p_.accel_noise; }
  /// Steps whose input was not finite (skipped), and corrections not applied (an
  /// ill-conditioned innovation).
  std::size_t skipped() const { return skipped_; }
  /// Steps and corrections whose state would have left the unit disc (|n_h|^2 < 0.99),
  /// brought back to its edge with the swing's initial spread (L and m_L are clamped to
  /// their range as they are corrected); and steps that lost their numbers, or whose
  /// corrections contradicted the estimate for kRestartAfter seconds of corrections (a
  /// normalized innovation above 23 at every one), and started the swing again, hanging
  /// (the disturbance, cable and payload kept).
  std::size_t projected() const { return projected_; }
  std::size_t restarts() const { return restarts_; }
  /// Of the restarts, those that started from the quasi-static cable direction: the effective
  /// gravity at the suspension point averaged over about a swing period (the cable lies along
  /// it when the load moves with the vehicle), where that is within 60 deg of the vertical;
  /// the others start hanging straight.
  std::size_t quasi_static_restarts() const { return quasi_static_restarts_; }

 private:
  void step(const Vec3& f_B, const Vec3& rpy, double dt, double thrust, bool correct_now);
  SwingState derivative(const SwingState& x, const Vec3& s) const;
  // s plus the load's modelled drag per unit mass (the pendulum's effective gravity)
  Vec3 effective_gravity(const SwingState& x, const Vec3& s) const;
  // the accelerometer's three axes without the thrust (body z then adds -thrust / m_c)
  Vec3 measurement(const SwingState& x, const Vec3& s, const Mat3& R_NB) const;
  // the Joseph-form correction with innovation y, Jacobian H and noise R; false if not applied
  bool correct(SwingState& x, SwingCovariance& P, const Vec2& y,
               const Eigen::Matrix<double, 2, kSwingStates>& H, const Mat2& R);
  bool admissible(const SwingState& x) const;
  // the step's result taken: finite, brought back to the admissible set if it left it
  void accept(SwingState& x, SwingCovariance& P);
  void project(SwingState& x, SwingCovariance& P) const;
  void restart();
  SwingEstimatorParams p_;
  SwingState x_ = SwingState::Zero();
  SwingCovariance P_ = SwingCovariance::Identity();
  SwingState x_pred_ = SwingState::Zero();
  SwingCovariance P_pred_ = SwingCovariance::Identity(), F_ = SwingCovariance::Identity();
  bool held_ = false;
  double vertical_bias_ = 0.0, vertical_bias_sigma_ = -1.0;        // < 0: not known
  Vec3 velocity_ = Vec3::Zero(), velocity_change_ = Vec3::Zero();  // set_velocity()'s
  bool velocity_known_ = false;
  std::size_t skipped_ = 0, projected_ = 0, restarts_ = 0, quasi_static_restarts_ = 0;
  Vec3 s_mean_ = Vec3::Zero();  // the effective gravity over about a swing period [m/s^2]
  bool have_s_mean_ = false;
  double inconsistent_time_ = 0.0;  // how long the samples have contradicted the estimate [s]
  double noise_var_ = 0.0;          // adaptive_noise: the accelerometer's variance [m^2/s^4]
};

}  // namespace slung
