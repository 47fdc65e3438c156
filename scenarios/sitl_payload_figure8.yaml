# ArduPilot SITL's own copter and slung payload (SIM_SlungPayload: 1 kg on 5 m, Cd 1 on
# 0.07 m^2), as in sitl_payload_step.yaml, flying the Sec. 7.2 figure-8 (30 m x 15 m) at
# 5 m above ground, 10 s of hover first. For `slung fly` against ArduCopter (docs/flight.md):
#   slung fly scenarios/sitl_payload_figure8.yaml --connect tcp:127.0.0.1:5760 \
#     --sitl-takeoff 5 --start-here --read-params --payload-sysid 2 --flat-terrain --out results/sitl_figure8
name: sitl_payload_figure8
description: "ArduPilot SITL copter with SIM_SlungPayload (1 kg on 5 m): the figure-8"
vehicle:
  mass: 3.0
load:
  mass: 1.0
  length: 5.0
  damping: 0.0
plant:
  type: attitude_loop
wind:
  load_drag_area: 0.07
reference:
  v_max: 3.0
  a_max: 2.0
  j_max: 3.0
mission:
  type: waypoints
  start_delay: 10.0
  acceptance_radius: 2.0
  waypoints: [[5.74, 5.303, -5], [10.607, 7.5, -5], [13.858, 5.303, -5], [15, 0, -5],
              [13.858, -5.303, -5], [10.607, -7.5, -5], [5.74, -5.303, -5], [0, 0, -5],
              [-5.74, 5.303, -5], [-10.607, 7.5, -5], [-13.858, 5.303, -5], [-15, 0, -5],
              [-13.858, -5.303, -5], [-10.607, -7.5, -5], [-5.74, -5.303, -5], [0, 0, -5]]
damping:
  mode: zv+df+sigmoid
simulation:
  duration: 110.0
  initial:
    position: [0.0, 0.0, -5.0]
analysis:
  residual_window: route
