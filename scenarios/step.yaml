# The paper's Sec. 5.2 step: a 20 m move north at 10 m altitude with a constant wind force
# the controller does not know. Table 1 vehicle, starting gains (docs/model.md, choice 8),
# 50 Hz control, 1 kHz RK4 plant.
name: step
description: "Sec. 5.2 step, 20 m north, unknown constant wind"
vehicle:
  mass: 2.5
load:
  mass: 0.25
  length: 4.2
  damping: 0.05
environment:
  gravity: 9.81
wind:
  mean: [1.5, -1.0, 0.0]
controller:
  K1: [1.0, 1.0, 1.0]
  K2: [5.0, 5.0, 5.0, 1.0, 1.0]
  rho: 1.0
  epsilon: 1.0e-3
reference:
  omega0: 1.0
  zeta: 1.0
  v_max: 4.0
  a_max: 7.0
  j_max: 10.0
mission:
  type: step
  step: [20.0, 0.0, 0.0]
simulation:
  duration: 60.0
  control_rate: 50.0
  plant_rate: 1000.0
  initial:
    position: [0.0, 0.0, -10.0]
    velocity: [0.0, 0.0, 0.0]
    load_angles_deg: [0.0, 0.0]
