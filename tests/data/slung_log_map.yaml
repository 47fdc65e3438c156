# The column map of slung's own log.csv (slung run, docs/outputs.md), for slung estimate --map:
#   slung estimate results/run/log.csv --map tests/data/slung_log_map.yaml --scenario S.yaml --out DIR
time: {column: t_s, unit: s}
frame: ned
body: frd
attitude: {euler: [roll_rad, pitch_rad, yaw_rad], unit: rad}
imu: {accel: [imu_f_x_mps2, imu_f_y_mps2, imu_f_z_mps2], unit: m/s^2}
position: {columns: [p_n_m, p_e_m, p_d_m], unit: m}
velocity: {columns: [v_n_mps, v_e_mps, v_d_mps]}
payload: {angles: [phi_L_rad, theta_L_rad], unit: rad}
