# The paper's set-up (section VI): a hand-held rig with three MPU-9150 IMUs mounted a few degrees
# apart around the camera, 342 Hz IMUs, a 30 fps camera looking at a screen of six AprilTags,
# 44 tracks of 10 s aided + 5 s open loop. The default scenario.
#
# Systematic errors that make BAC's hypothesis (section IV) hold: on top of the MPU-9150's
# stochastic noise, each IMU axis carries its own slowly varying scale and bias error (drift with
# tau 20-40 s, regime switches every 15-25 s on average, i.e. much slower than the 1 s BAC
# window and the 5 s open loop), with magnitudes that differ across axes and IMUs, so the axis
# that fitted best a moment ago keeps predicting best for a few seconds.
# Sizes are within what MEMS datasheets allow (scale stability of a few 0.1 %, bias stability of
# a few 0.01 deg/s); they were not tuned to produce a result.
name: paper
description: "Paper-like rig: three MPU-9150s, slowly non-stationary per-axis scale and bias errors"
seed: 1
imu_rate_hz: 342

imus:
  - name: imu1
    mounting_rpy_deg: [0.0, 0.0, 0.0]
    position_m: [0.03, 0.0, 0.0]
    preset: mpu9150
    scale_error: [0.011, -0.007, 0.014]   # rig constants, estimated by stage A
    cross_axis: [0.006, -0.004, 0.009]
    temperature: {t0_degc: 31.0, ramp_degc_per_s: 0.004, amplitude_degc: 0.3, period_s: 240.0}
    scale_drift: {sigma: [0.0015, 0.0050, 0.0020], tau_s: 30.0}
    bias_drift: {sigma: [3.0e-4, 9.0e-4, 4.0e-4], tau_s: 20.0}
    scale_regime: {sigma: [0.0010, 0.0030, 0.0015], mean_dwell_s: 20.0}
    bias_regime: {sigma: [2.0e-4, 6.0e-4, 3.0e-4], mean_dwell_s: 15.0}
  - name: imu2
    mounting_rpy_deg: [2.0, -3.0, 1.5]
    position_m: [-0.03, 0.0, 0.0]
    preset: mpu9150
    scale_error: [-0.009, 0.012, 0.006]
    cross_axis: [-0.005, 0.008, -0.003]
    temperature: {t0_degc: 32.0, ramp_degc_per_s: 0.005, amplitude_degc: 0.3, period_s: 300.0}
    scale_drift: {sigma: [0.0045, 0.0015, 0.0030], tau_s: 40.0}
    bias_drift: {sigma: [8.0e-4, 3.0e-4, 6.0e-4], tau_s: 25.0}
    scale_regime: {sigma: [0.0030, 0.0010, 0.0020], mean_dwell_s: 25.0}
    bias_regime: {sigma: [5.0e-4, 2.0e-4, 4.0e-4], mean_dwell_s: 20.0}
  - name: imu3
    mounting_rpy_deg: [-2.5, 1.5, -2.0]
    position_m: [0.0, 0.03, 0.0]
    preset: mpu9150
    scale_error: [0.005, 0.009, -0.012]
    cross_axis: [0.007, 0.003, -0.006]
    temperature: {t0_degc: 30.0, ramp_degc_per_s: 0.003, amplitude_degc: 0.3, period_s: 200.0}
    scale_drift: {sigma: [0.0025, 0.0030, 0.0050], tau_s: 30.0}
    bias_drift: {sigma: [5.0e-4, 6.0e-4, 9.0e-4], tau_s: 20.0}
    scale_regime: {sigma: [0.0015, 0.0020, 0.0030], mean_dwell_s: 20.0}
    bias_regime: {sigma: [3.0e-4, 4.0e-4, 6.0e-4], mean_dwell_s: 15.0}

motion:
  kind: handheld
  rate_rms_dps: 40.0
  bandwidth_hz: 1.5
  max_tilt_deg: 20.0
  translation_rms_m: 0.02

calibration_motion:
  kind: calibration

camera:
  rate_hz: 30.0
  width_px: 640
  height_px: 480
  fovy_deg: 42.5
  pixel_noise_sigma: 2.0

screen:
  distance_m: 0.6
  tag_size_m: 0.08
  rows: 2
  cols: 3

protocol:
  tracks: 44
  aided_s: 10.0
  open_loop_s: 5.0
  calibration_s: 60.0
  bac_window: 30
  bac2_imus: "2,3"
