# Two-IMU variant of the paper's rig: paper.yaml's imu1 and imu2 only (the pair the paper's BAC-2
# uses, its IMUs 2 and 3), renumbered imu0 and imu1, with the same error models. BAC composes
# each axis from the better of the two.
base: paper.yaml
name: paper-2imu
description: "Paper-like rig with two IMUs (the paper's IMUs 2 and 3)"

imus:
  - {base_imu: imu1, name: imu0}
  - {base_imu: imu2, name: imu1}

protocol:
  bac2_imus: ""   # with two IMUs BAC itself is BAC-2
