# Sec. 7.1: the Sec. 5.2 step (20 m north, unknown constant wind) with the proposed swing
# damping of Fig. 14: ZV input shaper + delayed feedback through the sigmoid schedule.
# Compare the modes with
#   slung compare scenarios/step_damped.yaml --modes none,zv,df,zv+df,zv+df+sigmoid --out results/step_damped
name: step_damped
description: "Sec. 7.1 step with ZV shaping, delayed feedback and the sigmoid schedule"
wind:
  mean: [1.5, -1.0, 0.0]
mission:
  type: step
  step: [20.0, 0.0, 0.0]
damping:
  mode: zv+df+sigmoid
  tuning_length: auto       # tuned for the true cable (load.length)
  feedback_gain: 0.325      # eq. (64)
  feedback_delay: auto      # 0.325 * 2 pi / w_d, eq. (64)
  sigmoid: {threshold: 0.05, window: 2.0, k: 30.0, p_c: 0.7}
simulation:
  duration: 60.0
  control_rate: 50.0
  plant_rate: 1000.0
  initial:
    position: [0.0, 0.0, -10.0]
analysis:
  residual_window: after_arrival
