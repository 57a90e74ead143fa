# Regression scenario: the paper's rig with the synthetic reference (no rendering), the true
# calibration (no stage-A solve) and 12 tracks, so that it runs in seconds.
base: ../../experiments/scenarios/paper.yaml
name: golden-paper-synthetic
camera: {render: false}
protocol: {tracks: 12, stage_a: truth}
