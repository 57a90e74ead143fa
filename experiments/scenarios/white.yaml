# Identical IMUs with only stochastic errors: MPU-9150 white rate noise and a bias random walk,
# no constant, scale, temperature, output-stage or systematic errors. The errors of the IMUs are
# independent and equally large on every axis, so no axis is better than another beyond chance:
# averaging (AVE) should win over BAC here.
base: paper.yaml
name: white
description: "Identical IMUs, white noise and bias random walk only: averaging should win"

imu_defaults:
  preset: ideal
  gyroscope_noise_density: 8.73e-5   # 0.005 deg/s/sqrt(Hz), the MPU-9150 datasheet figure
  gyroscope_random_walk: 3.0e-6

imus:
  - {name: imu0, mounting_rpy_deg: [0.0, 0.0, 0.0], position_m: [0.03, 0.0, 0.0]}
  - {name: imu1, mounting_rpy_deg: [2.0, -3.0, 1.5], position_m: [-0.03, 0.0, 0.0]}
  - {name: imu2, mounting_rpy_deg: [-2.5, 1.5, -2.0], position_m: [0.0, 0.03, 0.0]}
