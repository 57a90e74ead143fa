"""bacsim.read_recording and bacsim.recording_formats: a small EuRoC recording written here is
read by detection (format euroc) and by name, its rates and stamps as written; --format's errors
(an unknown name listing the known ones, bacsim on a folder without the simulator's truth, a folder
no format detects) reach Python as exceptions naming what and where."""
import math
import os

import numpy as np
import pytest

import bacsim

EPOCH_NS = 1700000000000000000


def write_recording(root, n=400, rate_hz=200.0):
    """imu0 and imu1 (rates 0.5 sin(t), 0.3 cos(2t), 0.1 [rad/s], imu1 the negative) and an
    attitude0 reference (identity at 20 Hz)."""
    rates = []
    for k, sign in ((0, 1.0), (1, -1.0)):
        d = os.path.join(root, "mav0", "imu%d" % k)
        os.makedirs(d)
        rows = []
        with open(os.path.join(d, "data.csv"), "w") as f:
            f.write("#timestamp [ns],w_x,w_y,w_z\n")
            for i in range(n):
                t = i / rate_hz
                w = [sign * 0.5 * math.sin(t), sign * 0.3 * math.cos(2 * t), sign * 0.1]
                rows.append(w)
                f.write("%d,%.17g,%.17g,%.17g\n" % (EPOCH_NS + round(t * 1e9), *w))
        rates.append(np.array(rows))
    d = os.path.join(root, "mav0", "attitude0")
    os.makedirs(d)
    with open(os.path.join(d, "data.csv"), "w") as f:
        f.write("#timestamp [ns],q_w,q_x,q_y,q_z\n")
        for j in range(int(n / rate_hz * 20)):
            f.write("%d,1,0,0,0\n" % (EPOCH_NS + j * 50000000))
    return rates


def test_formats_in_detection_order():
    names = [name for name, _ in bacsim.recording_formats()]
    assert names[:2] == ["bacsim", "euroc"]
    assert all(desc for _, desc in bacsim.recording_formats())


def test_read_by_detection_and_by_name(tmp_path):
    rates = write_recording(str(tmp_path))
    r = bacsim.read_recording(str(tmp_path))
    assert r["format"] == "euroc"
    assert r["epoch_ns"] == EPOCH_NS
    assert [i["name"] for i in r["imus"]] == ["imu0", "imu1"]
    for imu, w in zip(r["imus"], rates):
        assert imu["w"].shape == (400, 3)
        np.testing.assert_array_equal(imu["w"], w)  # %.17g: the same doubles
        np.testing.assert_allclose(imu["t_s"], np.arange(400) / 200.0, atol=1e-12)
        assert imu["rate_hz"] == pytest.approx(200.0)
    assert r["reference"]["source"] == "attitude0"
    assert r["reference"]["R_w_m"].shape == (40, 3, 3)
    assert r["ground_truth"] is None
    named = bacsim.read_recording(str(tmp_path), format="euroc")
    np.testing.assert_array_equal(named["imus"][1]["w"], r["imus"][1]["w"])


def test_format_errors_name_what_and_where(tmp_path):
    write_recording(str(tmp_path / "rec"))
    with pytest.raises(ValueError, match=r"--format 'tum': unknown recording format; known: auto \(by detection\), bacsim, euroc"):
        bacsim.read_recording(str(tmp_path / "rec"), format="tum")
    with pytest.raises(RuntimeError, match=r"bacsim_truth.yaml' is missing: .* is not a bacsim dataset"):
        bacsim.read_recording(str(tmp_path / "rec"), format="bacsim")
    os.makedirs(str(tmp_path / "empty"))
    with pytest.raises(ValueError, match=r"empty: no recording format detects it"):
        bacsim.read_recording(str(tmp_path / "empty"))
