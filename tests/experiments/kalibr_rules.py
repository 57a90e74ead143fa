"""Kalibr's reading rules, restated in our words, as checks on the Kalibr-style files bacsim writes.

Kalibr reads its yaml with a YAML 1.1 parser (PyYAML's safe loader here, as there), so a number
without a decimal point is an int and Kalibr refuses it where it wants a float. The rules:

camchain (`*-camchain-imucam.yaml`): top-level cam0, cam1, ...; each camera has
  camera_model      a string (pinhole)
  intrinsics        4 floats fu, fv, pu, pv (pinhole)
  distortion_model  a string; distortion_coeffs a list of floats (4 for radtan)
  resolution        2 integers w, h
  rostopic          a string
  T_cam_imu         4x4 floats, last row 0 0 0 1
  timeshift_cam_imu a float (0.0, never 0 or -0)
  cam_overlaps      a list of camera indices (may be empty)
IMU input file (what `--imu` takes, one file per IMU): at top level rostopic (e.g. /imu0),
  update_rate (float Hz) and accelerometer_noise_density, accelerometer_random_walk,
  gyroscope_noise_density, gyroscope_random_walk (floats, SI units).
IMU results layout (`*-imu.yaml`, its own file beside the input files): top-level imu0, imu1, ...
  each with the input keys, T_i_b (4x4 floats), model, time_offset (float),
  accelerometers {M: 3x3 floats}, gyroscopes {M, A, C_gyro_i: 3x3 floats}.
Bag creator folder: files imu*.csv (a header line, then timestamp_ns, omega_x..z, alpha_x..z) and
  folders cam*/ of images named <timestamp_ns>.png.
"""
import csv
import glob
import os

import yaml


def _is_float(x):
    return type(x) is float


def _float_list(x, n):
    return isinstance(x, list) and len(x) == n and all(_is_float(v) for v in x)


def _float_matrix(x, rows, cols):
    return isinstance(x, list) and len(x) == rows and all(_float_list(r, cols) for r in x)


def load(path):
    with open(path) as f:
        text = f.read()
    if text.startswith("%YAML:1.0"):
        return None, [path + ": starts with %YAML:1.0, which a YAML parser refuses"]
    return yaml.safe_load(text), []


def check_camchain(path):
    """The problems Kalibr's camchain reader would find in path (empty: none)."""
    doc, bad = load(path)
    if bad:
        return bad
    cams = sorted(k for k in doc if k.startswith("cam"))
    if not cams or cams != ["cam%d" % i for i in range(len(cams))]:
        bad.append("%s: top-level keys cam0, cam1, ... (got %s)" % (path, sorted(doc)))
    for name in cams:
        c, w = doc[name], "%s: %s." % (path, name)
        if c.get("camera_model") != "pinhole":
            bad.append(w + "camera_model is not pinhole")
        if not _float_list(c.get("intrinsics"), 4):
            bad.append(w + "intrinsics are not 4 floats: %r" % (c.get("intrinsics"),))
        if not isinstance(c.get("distortion_model"), str):
            bad.append(w + "distortion_model missing")
        if not _float_list(c.get("distortion_coeffs"), 4):
            bad.append(w + "distortion_coeffs are not 4 floats: %r" % (c.get("distortion_coeffs"),))
        res = c.get("resolution")
        if not (isinstance(res, list) and len(res) == 2 and all(type(v) is int and v > 0 for v in res)):
            bad.append(w + "resolution is not 2 positive integers: %r" % (res,))
        if not isinstance(c.get("rostopic"), str) or not c["rostopic"].startswith("/"):
            bad.append(w + "rostopic missing")
        T = c.get("T_cam_imu")
        if not _float_matrix(T, 4, 4) or T[3] != [0.0, 0.0, 0.0, 1.0]:
            bad.append(w + "T_cam_imu is not a 4x4 float transform")
        if not _is_float(c.get("timeshift_cam_imu")):
            bad.append(w + "timeshift_cam_imu is not a float: %r" % (c.get("timeshift_cam_imu"),))
        if not isinstance(c.get("cam_overlaps"), list):
            bad.append(w + "cam_overlaps is not a list")
    return bad


INPUT_KEYS = ("accelerometer_noise_density", "accelerometer_random_walk", "gyroscope_noise_density",
              "gyroscope_random_walk", "update_rate")


def _check_input_keys(m, w, topic):
    bad = []
    if m.get("rostopic") != topic:
        bad.append(w + "rostopic is %r, not %s" % (m.get("rostopic"), topic))
    for k in INPUT_KEYS:
        if not _is_float(m.get(k)) or m[k] < 0:
            bad.append(w + "%s is not a float >= 0: %r" % (k, m.get(k)))
    if _is_float(m.get("update_rate")) and not m["update_rate"] > 0:
        bad.append(w + "update_rate is not > 0")
    return bad


def check_imu_input(path, index):
    """The problems Kalibr's --imu reader would find in IMU index's input file."""
    doc, bad = load(path)
    if bad:
        return bad
    if not isinstance(doc, dict) or "imu0" in doc:
        return [path + ": not an IMU input file (top-level rostopic, update_rate, noise)"]
    return _check_input_keys(doc, path + ": ", "/imu%d" % index)


def check_imu_results(path, n):
    """The problems in a results-layout file of n IMUs."""
    doc, bad = load(path)
    if bad:
        return bad
    if sorted(doc) != ["imu%d" % i for i in range(n)]:
        return ["%s: top-level keys imu0..imu%d (got %s)" % (path, n - 1, sorted(doc))]
    for i in range(n):
        m, w = doc["imu%d" % i], "%s: imu%d." % (path, i)
        bad += _check_input_keys(m, w, "/imu%d" % i)
        if not _float_matrix(m.get("T_i_b"), 4, 4):
            bad.append(w + "T_i_b is not 4x4 floats")
        if not isinstance(m.get("model"), str) or not _is_float(m.get("time_offset")):
            bad.append(w + "model or time_offset (float) missing")
        if not _float_matrix((m.get("accelerometers") or {}).get("M"), 3, 3):
            bad.append(w + "accelerometers.M is not 3x3 floats")
        for k in ("M", "A", "C_gyro_i"):
            if not _float_matrix((m.get("gyroscopes") or {}).get(k), 3, 3):
                bad.append(w + "gyroscopes.%s is not 3x3 floats" % k)
    return bad


def check_imu_files(results_path, n):
    """The results file and the n input files beside it (calib-imu.yaml -> calib-imu0.yaml, ...)."""
    bad = check_imu_results(results_path, n)
    stem = results_path[:-len(".yaml")]
    for i in range(n):
        p = "%s%d.yaml" % (stem, i)
        bad += check_imu_input(p, i) if os.path.isfile(p) else [p + ": the IMU input file is missing"]
    return bad


def discover_bag_folder(folder):
    """The bag creator's view of a folder: {topic: [stamps_ns]} for imu*.csv and cam*/ images, and
    the problems it would meet."""
    streams, bad = {}, []
    for path in sorted(glob.glob(os.path.join(folder, "imu*.csv"))):
        topic = "/" + os.path.basename(path)[:-4]
        with open(path, newline="") as f:
            rows = list(csv.reader(f))
        if not rows or len(rows[0]) != 7:
            bad.append(path + ": no 7-column header line")
            continue
        stamps = []
        for line, r in enumerate(rows[1:], 2):
            try:
                t = int(r[0])
                [float(x) for x in r[1:7]]
            except (ValueError, IndexError):
                bad.append("%s:%d: not timestamp_ns + 6 numbers" % (path, line))
                break
            if len(r) != 7 or len(r[0]) < 10:
                bad.append("%s:%d: 7 columns and a stamp of at least 1 s in ns" % (path, line))
                break
            stamps.append(t)
        streams[topic] = stamps
    for d in sorted(glob.glob(os.path.join(folder, "cam*"))):
        if not os.path.isdir(d):
            continue
        stamps = []
        for name in sorted(os.listdir(d)):
            base, ext = os.path.splitext(name)
            if ext != ".png" or not base.isdigit():
                bad.append("%s: not <timestamp_ns>.png" % os.path.join(d, name))
                continue
            stamps.append(int(base))
        streams["/" + os.path.basename(d) + "/image_raw"] = sorted(stamps)
    return streams, bad
