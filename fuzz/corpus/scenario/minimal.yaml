name: t
imus:
  - name: a
    preset: mpu9150
  - name: b
    gyroscope_noise_density: 1.0e-4
    C: [[1.01, 0, 0], [0.002, 0.99, 0], [0, 0.001, 1.02]]
