# Sec. 7.2: a figure-8 route (lemniscate of Gerono, 30 m x 15 m, 10 m altitude) flown
# through the reference model after a 20 s hover, with an unknown constant wind, and the
# proposed swing damping (ZV + delayed feedback + sigmoid schedule). The residual-swing
# metrics cover the whole route (from departure to the end).
#   slung compare scenarios/figure8.yaml --modes none,zv+df+sigmoid --out results/figure8
name: figure8
description: "Sec. 7.2 figure-8 after a 20 s hover, swing damping on"
wind:
  mean: [1.0, 1.0, 0.0]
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
