# The Sec. 5.2 step as flown: the force goes through the Appendix A mapping to an
# autopilot-like attitude loop (motor lag 30 ms), the controller sees GNSS/INS and encoder
# measurements, and the wind is 3.5 m/s from the south-west quadrant with Dryden gusts
# (W20 = 5 m/s: sigma_u = 0.94 m/s, gusts to about 6 m/s), acting through drag.
#   slung compare scenarios/step_flight.yaml --modes none,zv+df+sigmoid --out results/step_flight
name: step_flight
description: "Sec. 5.2 step with attitude loop, sensor noise, 3.5 m/s wind and gusts"
plant:
  type: attitude_loop
  attitude:
    inertia: [0.03, 0.03, 0.05]
    time_constant: 0.15
    max_rate_deg_s: 200.0
    rate_bandwidth: 25.0
    motor_time_constant: 0.03
wind:
  mean: [0.0, 0.0, 0.0]
  velocity: [2.5, 2.5, 0.0]
  drag_area: 0.1
  load_drag_area: 0.01
  turbulence: {w20: 5.0, altitude: auto, seed: 11}
sensors:
  enabled: true
  seed: 5
  gnss: {position_noise: 0.02, velocity_noise: 0.02, rate: 50.0, latency: 0.04}
  encoders: {noise_deg: 0.1, resolution_deg: 0.0879, rate: 50.0, rate_filter_cutoff: 3.0}
  payload: {enabled: true, position_noise: 0.1, velocity_noise: 0.05, rate: 10.0, latency: 0.1}  # its GNSS
  # the autopilot's IMU as it reports it (filtered, 50 Hz): vibration-level noise, a residual
  # calibration bias and its drift, for a small autopilot (docs/validation.md)
  imu: {enabled: true, rate: 50.0, accel_noise: 0.05, accel_bias: 0.05, accel_bias_drift: 0.002,
        gyro_noise: 0.005, gyro_bias: 0.002, gyro_bias_drift: 0.0001}
# the swing estimator (estimator.type imu) assumes the simulated IMU's noise
estimator: {accel_noise: 0.05}
mission:
  type: step
  step: [20.0, 0.0, 0.0]
damping:
  mode: none
simulation:
  duration: 60.0
  initial:
    position: [0.0, 0.0, -10.0]
