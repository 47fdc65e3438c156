# ArduPilot SITL's own copter and slung payload (SIM_SlungPayload) as slung models them, for
# `slung fly` against ArduCopter with its payload simulation (docs/flight.md): SITL's default
# multicopter (3.0 kg) with SIM_SLUP_WEIGHT 1 kg on SIM_SLUP_LINELEN 5 m, drag Cd 1 on
# 0.07 m^2 (SIM_SLUP_DRAG 1), no wind; the 20 m step north of Sec. 5.2, 5 m above ground.
#   arducopter --model quad ... (SIM_SLUP_ENABLE 1, SIM_SLUP_WEIGHT 1, SIM_SLUP_LINELEN 5)
#   slung fly scenarios/sitl_payload_step.yaml --connect tcp:127.0.0.1:5760 --sitl-takeoff 5 \
#     --start-here --read-params --payload-sysid 2 --flat-terrain --out results/sitl_payload_step
name: sitl_payload_step
description: "ArduPilot SITL copter with SIM_SlungPayload (1 kg on 5 m): 20 m step north"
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
controller:
  K1: [1.0, 1.0, 1.0]
  K2: [5.0, 5.0, 5.0, 1.0, 1.0]
reference:
  omega0: 1.0
  zeta: 1.0
  v_max: 4.0
  a_max: 7.0
  j_max: 10.0
mission:
  type: step
  step: [20.0, 0.0, 0.0]
damping:
  mode: zv+df+sigmoid
simulation:
  duration: 60.0
  initial:
    position: [0.0, 0.0, -5.0]
