#pragma once
// The closed loop as the sampled-data system it is, linearized about hover or a
// constant-velocity leg (docs/damping.md, "Analysis"). The loop is the one the simulator
// flies: the FlightController (damping, load estimator, controller, force-to-attitude) and
// the SimulatedVehicle (plant or attitude loop, sensors) stepped through a ClosedLoop, on a
// reference r(t) = r0 + V t in place of the route and the reference model. Its state x_k is
// what each part names in visit_state() (core/loop_state.hpp): the plant (p, v, phi_L,
// theta_L and rates first; positions relative to the reference), the body and motors, the
// sensors' delay lines, held samples and rate filter, the delayed feedback's angle history
// (63)-(65), the load estimator's filter and the controller's own states (w_hat and
// alpha_4:5 of Theorem 1, an integrator, ...). What moves with the reference alone (the
// reference model, the input shapers, the schedule's window), counters, covariances and the
// parameters an estimator identifies are held as they are at the operating point.
//
// One step of the map x_k -> x_{k+M} spans M control periods: one, or the smallest whole
// number in which every slower sampling (GNSS, encoders, IMU, a payload receiver, a
// controller's own sample_period()) repeats. The Jacobian A = df/dx at the steady operating
// point comes from central differences of that map, so it is the linearization of exactly
// what the simulator integrates, for every registered controller and estimator that can be
// copied (clone()); its eigenvalues z_i decide stability (|z_i| < 1), and
// s_i = ln(z_i) / (M T) gives each mode's frequency and damping ratio. Gusts, noise,
// quantization, dropouts and identify_first's hold are left out (disturbances, start-up).
//
// Not a real-time path: it allocates, and it reports problems in `why` instead of throwing.

#include <Eigen/Dense>
#include <complex>
#include <string>
#include <vector>

#include "slung/sim/config.hpp"

namespace slung {

struct LoopAnalysisOptions {
  /// The leg: the reference moves at this constant velocity [m/s] (zero: hover).
  Vec3 velocity_N = Vec3::Zero();
  /// Multiplies G_d of the delayed feedback (the gain margin is found by scaling it).
  double gain_scale = 1.0;
  /// Delay added to tau_d [s], rounded to control periods (may be negative, down to one
  /// period in all).
  double extra_delay = 0.0;
  /// Relative step of the central differences.
  double epsilon = 1e-6;
  /// The loop flies at least this long [s] from rest, the feedback off, before Newton's
  /// method finds its operating point: what the analysis holds there (an estimator's
  /// covariance, the schedule's window, blends) converges meanwhile.
  double settle_time = 120.0;
};

/// A swing mode: a complex pair of A dominated by the load angles.
struct SwingMode {
  std::complex<double> z;      ///< the discrete eigenvalue (Im > 0)
  double frequency = 0.0;      ///< |s| [rad/s], s = ln(z) / T
  double damping_ratio = 0.0;  ///< -Re(s) / |s| [-]
  double participation = 0.0;  ///< share of the load angles in the plant part of the mode [-]
};

/// The linearized loop about its operating point.
struct LoopModel {
  bool valid = false;
  std::string why;         ///< why not valid (no operating point, controller not supported)
  double period = 0.02;    ///< M T: the time one step of A spans [s]
  int lift = 1;            ///< M: control periods one step of A spans
  Eigen::MatrixXd A;       ///< x_{k+1} - x* = A (x_k - x*)
  Eigen::VectorXd x_star;  ///< the operating point
  std::vector<std::string> state_names;
  double schedule_gain = 0.0;      ///< weight of xi_D at the operating point (0 without df)
  double feedback_gain = 0.0;      ///< G_d in the loop [-] (scaled)
  double feedback_delay = 0.0;     ///< tau_d in the loop [s] (whole periods)
  std::vector<std::string> notes;  ///< what the model leaves out for this configuration
};

/// What the analysis reports.
struct LoopAnalysis {
  LoopModel model;
  std::vector<std::complex<double>> eigenvalues;  ///< of A, largest modulus first
  double spectral_radius = 0.0;                   ///< max |z_i|
  bool stable = false;                            ///< spectral_radius < 1
  std::vector<SwingMode> swing_modes;             ///< least damped first (two: x and y swing)
  /// Gain margin of the damping loop: the factor on G_d at which the loop loses stability
  /// (NaN without df; +inf if it stays stable up to the search bound; < 1 if unstable now).
  double gain_margin = 0.0;
  /// Delay margin: the added delay [s] at which the loop loses stability (NaN without df,
  /// +inf up to the search bound of one more tau_d), and the largest cut of the delay it
  /// stands (the loop also fails with too little delay) [s].
  double delay_margin = 0.0;
  double delay_cut_margin = 0.0;
};

/// The loop's linearization (valid = false, saying why, where it cannot be made).
LoopModel linearize_loop(const Config& config, const LoopAnalysisOptions& options = {});

/// Spectral radius of A (NaN if the model is not valid).
double loop_spectral_radius(const Config& config, const LoopAnalysisOptions& options = {});

/// Eigenvalues, swing modes and, with margins = true, the gain and delay margins.
LoopAnalysis analyze_loop(const Config& config, const LoopAnalysisOptions& options = {},
                          bool margins = true);

/// Spectral radius over a grid of (G_d, tau_d) [-, s]: radius(i, j) at gains[i], delays[j].
Eigen::MatrixXd stability_map(const Config& config, const std::vector<double>& gains,
                              const std::vector<double>& delays,
                              const LoopAnalysisOptions& options = {});

/// One point of the map over the true cable length (the controller and damping keep their
/// tuning): spectral radius and the least-damped swing mode.
struct CablePoint {
  double length = 0.0;  ///< [m]
  double spectral_radius = 0.0;
  SwingMode swing;
};
std::vector<CablePoint> cable_map(const Config& config, const std::vector<double>& lengths,
                                  const LoopAnalysisOptions& options = {});

/// The simulated counterpart of the linear analysis at hover: the nonlinear loop (the
/// Simulator, every part as flown) holding its initial position from a small initial swing
/// [deg] in the mean wind, gusts and sensor noise off, over `duration` [s], with G_d scaled
/// by options.gain_scale and options.extra_delay added to tau_d. Returns the growth of the
/// swing's oscillation about its mean: its largest deviation over the last quarter of the run
/// over that in its first two pendulum periods or over that in the third quarter, whichever
/// is larger (> 1: grown or growing, unstable; +inf if the run diverged).
double simulated_swing_growth(const Config& config, const LoopAnalysisOptions& options = {},
                              double duration = 120.0, double initial_swing_deg = 2.0);

/// The gain margin found by simulation: the factor on G_d in [lo, hi] at which
/// simulated_swing_growth() crosses 1, by bisection to `tolerance` (+inf if stable at hi,
/// NaN if not stable at lo).
double simulated_gain_margin(const Config& config, const LoopAnalysisOptions& options = {},
                             double lo = 0.5, double hi = 4.0, double tolerance = 0.01);

/// What `slung tune` searches and the margins it keeps.
struct TuneOptions {
  std::vector<double> gains = {0.05, 0.1, 0.15, 0.2, 0.25, 0.3, 0.35, 0.4, 0.5, 0.6, 0.8};
  /// tau_d as fractions of the loop's swing period without feedback (the paper's (64) is
  /// 0.325 of the free pendulum's)
  std::vector<double> delay_fractions = {0.05, 0.1,  0.15, 0.2, 0.25, 0.3, 0.35,
                                         0.4,  0.45, 0.5,  0.6, 0.7,  0.8};
  double gain_factor = 2.0;      ///< stable at this factor on the chosen G_d
  double delay_factor = 1.5;     ///< stable at this factor on the chosen tau_d
  double cable_tolerance = 0.2;  ///< stable with the true cable this fraction shorter or longer
};

/// The tuning for the vehicle: the (G_d, tau_d) of the grid whose least-damped swing mode is
/// the most damped among those that keep the margins, and the shaper's frequency and damping
/// from the coupled closed-loop swing mode it meets (without feedback when the schedule turns
/// it off in motion, with it otherwise).
struct TuneResult {
  bool found = false;
  std::string why;                ///< why nothing was found
  double feedback_gain = 0.0;     ///< G_d [-]
  double feedback_delay = 0.0;    ///< tau_d [s] (whole periods)
  double shaper_frequency = 0.0;  ///< damping.frequency [rad/s]
  double shaper_zeta = 0.0;       ///< damping.zeta [-]
  bool shaper_from_feedback_loop = false;
  SwingMode plain_swing;       ///< the loop's swing mode without feedback
  LoopAnalysis before, after;  ///< the configured and the tuned loop (with margins)
  int evaluated = 0;           ///< linearizations done
  int rejected = 0;            ///< better-damped candidates that failed a margin
};
TuneResult tune_damping(const Config& config, const TuneOptions& options = {});

}  // namespace slung
