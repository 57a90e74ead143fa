# The paper's rig with one axis of one IMU badly wrong: imu1's y axis has scale jumps of a few
# per cent and bias jumps of about 0.5 deg/s every 4 s on average (a damaged or out-of-spec
# sensor axis), far beyond its neighbours. Averaging carries a third of that error into every
# estimate; BAC should leave that axis out.
base: paper.yaml
name: failing-axis
description: "imu1's y axis badly wrong (large, frequent scale and bias jumps)"

imus:
  - base_imu: imu0
  - base_imu: imu1
    scale_regime: {sigma: [0.0030, 0.0300, 0.0020], mean_dwell_s: 4.0}
    bias_regime: {sigma: [5.0e-4, 8.7e-3, 4.0e-4], mean_dwell_s: 4.0}
  - base_imu: imu2
