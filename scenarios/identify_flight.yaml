# step_flight there and back on a cable the controller believes 20 % short (3.36 m; 4.2 m in
# truth) and a payload believed 20 % light, flown on the swing estimated from the IMU
# (estimator.type imu: the encoders are not read); the cable and the payload are identified
# from it. The first leg is flown with
# the damping held off (estimator.identify_first) so that its swing carries the cable's
# frequency; after 20 s of identification the damping retunes to the identified cable and
# blends in, and the leg back is flown damped (docs/estimation.md).
#   slung run scenarios/identify_flight.yaml --out results/identify_flight
name: identify_flight
description: "step_flight there and back: identify the cable with the damping held, then fly damped"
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
  payload: {enabled: true, position_noise: 0.1, velocity_noise: 0.05, rate: 10.0, latency: 0.1}
  imu: {enabled: true, rate: 50.0, accel_noise: 0.05, accel_bias: 0.05, accel_bias_drift: 0.002,
        gyro_noise: 0.005, gyro_bias: 0.002, gyro_bias_drift: 0.0001}
estimator:
  type: imu
  accel_noise: 0.05  # the simulated IMU's
  identify: true
  identify_first: 20.0
controller:
  model: {load_length: 3.36, load_mass: 0.2}
mission:
  type: waypoints
  waypoints: [[20.0, 0.0, -10.0], [0.0, 0.0, -10.0]]
  hold_time: 25.0
damping:
  mode: zv+df+sigmoid
simulation:
  duration: 110.0
  initial:
    position: [0.0, 0.0, -10.0]
