# Regression scenario: one badly wrong IMU axis, synthetic reference, true calibration, 12 tracks.
base: ../../experiments/scenarios/failing-axis.yaml
name: golden-failing-axis-synthetic
camera: {render: false}
protocol: {tracks: 12, stage_a: truth}
