name: s
seed: 7
imu_rate_hz: 200
imu_defaults: {preset: mpu9150, scale_error: [0.01, -0.02, 0.0], cross_axis: 0.001}
imus:
  - {name: a, mounting_rpy_deg: [0, 1, 2], position_m: 0.01, bias_gm: {sigma: 1e-4, tau_s: 30}}
  - {name: b, schedule: [{t_s: 1, bias: 0.001, scale: 0.0}, {t_s: 2, bias: [0, 0, 1e-3], scale: 0.01}]}
motion: {kind: handheld, rate_rms_dps: 30, bandwidth_hz: 1.0, max_tilt_deg: 15, pivot_fraction: 0.3}
calibration_motion: {kind: calibration}
camera: {rate_hz: 30, width_px: 320, height_px: 240, render: false, synthetic_noise_deg: 0.02}
screen: {distance_m: 0.5, rows: 1, cols: 2}
protocol: {tracks: 3, aided_s: 2, open_loop_s: 1, calibration_s: 5, bac_window: 20, max_condition: 4, criterion: replay, bac2_imus: "1,2", rate_hold: zero_order}
