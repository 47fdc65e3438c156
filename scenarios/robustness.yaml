# A robustness campaign on the paper's vehicle: the generator tuned for the nominal 4.2 m
# cable while the true cable spans 3.4-5.0 m, payload +-20 %, 0-4 m/s of wind with gusts
# acting through drag, and every damping mode.
#   slung sweep scenarios/robustness.yaml --runs 300 --seed 1 \
#     --vary 'load.length=uniform(3.4,5.0)' --vary 'load.mass=uniform(0.2,0.3)' \
#     --vary 'wind.velocity=uniform([0,0,0],[2.83,2.83,0])' \
#     --vary 'damping.mode=choice(none,zv,zvd,ei,df,zv+df,zv+df+sigmoid)' --out results/robustness
name: robustness
description: "Table 1 vehicle; cable, payload, wind and damping mode varied by slung sweep"
wind:
  mean: [0.0, 0.0, 0.0]
  velocity: [2.0, 2.0, 0.0]
  drag_area: 0.1
  load_drag_area: 0.01
  turbulence: {w20: 4.0}
damping:
  mode: zv+df+sigmoid
  tuning_length: 4.2
mission:
  type: step
  step: [20.0, 0.0, 0.0]
simulation:
  duration: 60.0
