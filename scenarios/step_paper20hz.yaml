# The same step as step.yaml, integrated as in the paper's MATLAB simulation (Sec. 5):
# single-rate RK4 at 20 Hz, the controller at the same rate.
name: step_paper20hz
description: "Sec. 5.2 step, paper's single-rate 20 Hz RK4"
wind:
  mean: [1.5, -1.0, 0.0]
mission:
  type: step
  step: [20.0, 0.0, 0.0]
simulation:
  duration: 60.0
  control_rate: 20.0
  plant_rate: 20.0
