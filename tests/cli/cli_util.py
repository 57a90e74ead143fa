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
