# A second vehicle for the controller benchmark (docs/benchmarks.md): a 1.2 kg quadrotor
# with a 0.3 kg load on a 1.5 m cable (swing period 2.5 s), flown as step_flight is:
# attitude loop with motor lag, GNSS/INS, encoders and a payload GNSS, 2.8 m/s of wind with
# Dryden gusts through drag, a 10 m step.
#   slung compare scenarios/small_quad_flight.yaml --controllers backstepping,pid,ardupilot_slung,geometric,lqr
name: small_quad_flight
description: "1.2 kg quadrotor, 0.3 kg load on 1.5 m: step with attitude loop, sensors and gusts"
vehicle:
  mass: 1.2
load:
  mass: 0.3
  length: 1.5
  damping: 0.005
plant:
  type: attitude_loop
  attitude:
    inertia: [0.012, 0.012, 0.02]
    time_constant: 0.1
    rate_bandwidth: 30.0
    motor_time_constant: 0.02
wind:
  velocity: [2.0, 2.0, 0.0]
  drag_area: 0.04
  load_drag_area: 0.005
  turbulence: {w20: 4.0, seed: 21}
sensors:
  enabled: true
  seed: 7
  gnss: {position_noise: 0.02, velocity_noise: 0.02, rate: 50.0, latency: 0.04}
  encoders: {noise_deg: 0.1, resolution_deg: 0.0879, rate: 50.0, rate_filter_cutoff: 3.0}
  payload: {enabled: true, position_noise: 0.1, velocity_noise: 0.05, rate: 10.0, latency: 0.1}  # its GNSS
  # the autopilot's IMU as it reports it (filtered, 50 Hz; docs/validation.md)
  imu: {enabled: true, rate: 50.0, accel_noise: 0.05, accel_bias: 0.05, accel_bias_drift: 0.002,
        gyro_noise: 0.005, gyro_bias: 0.002, gyro_bias_drift: 0.0001}
# the swing estimator (estimator.type imu) assumes the simulated IMU's noise
estimator: {accel_noise: 0.05}
mission:
  type: step
  step: [10.0, 0.0, 0.0]
damping:
  mode: none
simulation:
  duration: 40.0
