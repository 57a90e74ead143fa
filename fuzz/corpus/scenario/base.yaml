name: t
base: other.yaml
imus:
  - {name: a, base_imu: x}
