"""What the CLI tests share: running the built bacsim, collecting failed checks, the small
three-IMU scenario with a synthetic camera that `bacsim simulate` turns into recordings."""

import subprocess

failures = []


def check(cond, what):
    """Records a failed check (the test goes on, and fails at the end)."""
    if not cond:
        failures.append(what)
        print("FAIL: " + what)


def run(exe, args, cwd):
    return subprocess.run([exe] + args, capture_output=True, text=True, timeout=600, cwd=cwd)


def slurp(path):
    try:
        with open(path, "rb") as f:
            return f.read()
    except OSError as e:
        return "unreadable: %s" % e


def finish():
    """The exit status: 1 with the count of failed checks, else 0."""
    if failures:
        print("%d failed" % len(failures))
        return 1
    print("all checks passed")
    return 0


def three_imu_scenario(protocol):
    """Three MPU-9150-like IMUs at 200 Hz, a synthetic camera, the given protocol (YAML flow map)."""
    return """name: t
imu_rate_hz: 200
imus:
  - name: a
    preset: mpu9150
  - name: b
    preset: mpu9150
    mounting_rpy_deg: [3, -2, 1]
  - name: c
    preset: mpu9150
    mounting_rpy_deg: [-2, 1, 3]
camera: {render: false}
protocol: %s
""" % protocol


# Imu a with scale and bias drift, a 0.005 deg synthetic reference: stage A passes at
# systematic_scale=0 and fails at systematic_scale=100 (about 2 s a point), so a sweep over
# systematic_scale=0,100 has one good point and one failed one.
FRAGILE_STAGE_A_SCENARIO = """name: t
imu_rate_hz: 200
imus:
  - name: a
    preset: mpu9150
    scale_drift: {sigma: [0.002, 0.002, 0.002], tau_s: 30.0}
    bias_drift: {sigma: [4.0e-4, 4.0e-4, 4.0e-4], tau_s: 20.0}
  - name: b
    preset: mpu9150
    mounting_rpy_deg: [3, -2, 1]
  - name: c
    preset: mpu9150
    mounting_rpy_deg: [-2, 1, 3]
camera: {render: false, synthetic_noise_deg: 0.005}
protocol: {tracks: 3, aided_s: 4.0, open_loop_s: 2.0, calibration_s: 20.0, bac_window: 10}
"""
