# The paper's rig with the same sizes of per-axis scale and bias errors, but changing faster than
# BAC's window (1 s = 30 camera samples): drift correlation times of 0.2-0.4 s and regime switches
# every 0.3-0.5 s on average. What fitted best over the window says little about the next seconds:
# BAC's hypothesis fails and it should not beat averaging.
base: paper.yaml
name: fast-systematic
description: "Per-axis systematic errors changing faster than the BAC window: the hypothesis fails"

imus:
  - base_imu: imu0
    scale_drift: {tau_s: 0.3}
    bias_drift: {tau_s: 0.2}
    scale_regime: {mean_dwell_s: 0.4}
    bias_regime: {mean_dwell_s: 0.3}
  - base_imu: imu1
    scale_drift: {tau_s: 0.4}
    bias_drift: {tau_s: 0.25}
    scale_regime: {mean_dwell_s: 0.5}
    bias_regime: {mean_dwell_s: 0.4}
  - base_imu: imu2
    scale_drift: {tau_s: 0.3}
    bias_drift: {tau_s: 0.2}
    scale_regime: {mean_dwell_s: 0.4}
    bias_regime: {mean_dwell_s: 0.3}
