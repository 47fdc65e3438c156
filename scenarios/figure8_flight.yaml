# The Sec. 7.2 figure-8 as flown: attitude loop, sensor noise, 3.5 m/s wind with Dryden
# gusts through drag, 20 s hover first, swing damping zv+df+sigmoid.
#   slung compare scenarios/figure8_flight.yaml --modes none,zv+df+sigmoid --out results/figure8_flight
name: figure8_flight
description: "Sec. 7.2 figure-8 with attitude loop, sensor noise, wind and gusts"
plant:
  type: attitude_loop
  attitude: {motor_time_constant: 0.03}
wind:
  mean: [0.0, 0.0, 0.0]
  velocity: [2.5, 2.5, 0.0]
  drag_area: 0.1
  load_drag_area: 0.01
  turbulence: {w20: 5.0, seed: 12}
sensors:
  enabled: true
  seed: 6
  gnss: {position_noise: 0.02, velocity_noise: 0.02, rate: 50.0, latency: 0.04}
  encoders: {noise_deg: 0.1, resolution_deg: 0.0879, rate: 50.0}
  payload: {enabled: true, position_noise: 0.1, velocity_noise: 0.05, rate: 10.0, latency: 0.1}  # its GNSS
  # the autopilot's IMU as it reports it (filtered, 50 Hz): vibration-level noise, a residual
  # calibration bias and its drift, for a small autopilot (docs/validation.md)
  imu: {enabled: true, rate: 50.0, accel_noise: 0.05, accel_bias: 0.05, accel_bias_drift: 0.002,
        gyro_noise: 0.005, gyro_bias: 0.002, gyro_bias_drift: 0.0001}
# the swing estimator (estimator.type imu) assumes the simulated IMU's noise
estimator: {accel_noise: 0.05}
reference:
  v_max: 3.0
  a_max: 2.0
  j_max: 3.0
mission:
  type: waypoints
  start_delay: 20.0
  acceptance_radius: 2.0
  waypoints: [[5.74, 5.303, -10], [10.607, 7.5, -10], [13.858, 5.303, -10], [15, 0, -10],
              [13.858, -5.303, -10], [10.607, -7.5, -10], [5.74, -5.303, -10], [0, 0, -10],
              [-5.74, 5.303, -10], [-10.607, 7.5, -10], [-13.858, 5.303, -10], [-15, 0, -10],
              [-13.858, -5.303, -10], [-10.607, -7.5, -10], [-5.74, -5.303, -10], [0, 0, -10]]
damping:
  mode: zv+df+sigmoid
simulation:
  duration: 120.0
  initial:
    position: [0.0, 0.0, -10.0]
analysis:
  residual_window: route
