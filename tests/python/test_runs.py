"""Run folders from Python: a small `bacsim run` (three IMUs, synthetic camera, short tracks) read
through the module gives tracks.csv's and summary.json's numbers; the registry names are the
run's methods; compare of a run with itself finds no difference; the example of docs/python.md
runs. Needs BACSIM (the bacsim binary) and BACSIM_SOURCE_DIR in the environment."""
import csv
import json
import os
import re
import subprocess
import sys

import numpy as np
import pytest

import bacsim

SCENARIO = """name: py
imu_rate_hz: 200
imus:
  - {name: a, preset: mpu9150}
  - {name: b, preset: mpu9150, mounting_rpy_deg: [3, -2, 1]}
  - {name: c, preset: mpu9150, mounting_rpy_deg: [-2, 1, 3]}
camera: {render: false}
protocol: {tracks: 4, aided_s: 3.0, open_loop_s: 2.0, calibration_s: 10.0, bac_window: 10}
"""


@pytest.fixture(scope="module")
def run_dir(tmp_path_factory):
    work = tmp_path_factory.mktemp("run")
    scenario = work / "py.yaml"
    scenario.write_text(SCENARIO)
    out = work / "run"
    p = subprocess.run([os.environ["BACSIM"], "run", str(scenario), "--out", str(out), "--no-report", "--quiet",
                        "--threads", "2"], capture_output=True, text=True, timeout=600)
    assert p.returncode == 0, p.stdout + p.stderr
    return str(out)


def test_tracks_are_tracks_csv(run_dir):
    run = bacsim.read_run(run_dir)
    with open(os.path.join(run_dir, "tracks.csv"), newline="") as f:
        rows = [r for r in csv.DictReader(f)]
    assert len(rows) > 0
    df = run.frame()
    assert len(df) == len(rows)
    for r, (_, d) in zip(sorted(rows, key=lambda r: (int(r["track"]), r["method"], float(r["horizon_s"]))), df.iterrows()):
        assert (int(r["track"]), r["method"]) == (d.track, d.method)
        assert float(r["horizon_s"]) == d.horizon_s and float(r["angle_rad"]) == d.angle_rad
    a = run.angles("bac")
    assert a.shape == (4, len(run.horizons_s)) and np.all(a >= 0)
    assert list(run.track_numbers()) == [0, 1, 2, 3]
    assert list(run.axis_choice().columns) == ["track", "axis", "bac_imu", "oracle_imu", "fallback", "condition"]
    assert run.info()["imus"] == 3 and run.info()["tracks"] == 4


def test_summary_numbers_are_summary_json(run_dir):
    with open(os.path.join(run_dir, "summary.json")) as f:
        js = json.load(f)
    ours = bacsim.summary_of(run_dir)
    found = 0
    text = json.dumps(js)
    for method, m in ours["methods"].items():
        assert method in text
        for h in m["horizons"]:
            assert np.isfinite(h["mean_rad"]) and h["mean_rad"] >= 0
    # The mean error of every method at every tested horizon, as summary.json states it.
    def walk(node):
        nonlocal found
        if isinstance(node, dict):
            if "method" in node and "horizons" in node and isinstance(node["horizons"], list):
                mine = {h["horizon_s"]: h for h in ours["methods"][node["method"]]["horizons"]}
                for h in node["horizons"]:
                    if "mean_rad" in h and h.get("horizon_s") in mine:
                        assert h["mean_rad"] == mine[h["horizon_s"]]["mean_rad"]
                        found += 1
            for v in node.values():
                walk(v)
        elif isinstance(node, list):
            for v in node:
                walk(v)
    walk(js)
    assert found > 0, "no per-horizon mean_rad compared with summary.json"
    # Straight from the tracks: the mean over the tracks of bac at the first horizon.
    run = bacsim.read_run(run_dir)
    h0 = ours["methods"]["bac"]["horizons"][0]
    col = int(np.argmin(np.abs(run.horizons_s - h0["horizon_s"])))
    assert abs(run.angles("bac")[:, col].mean() - h0["mean_rad"]) < 1e-15


def test_registry_names_are_the_runs_methods(run_dir):
    run = bacsim.read_run(run_dir)
    assert sorted(bacsim.method_names(3)) == run.methods


def test_compare_of_a_run_with_itself(run_dir):
    r = bacsim.compare(run_dir, run_dir, bootstrap=200)
    assert r["worse"] == [] and r["tracks"] == [0, 1, 2, 3]
    assert set(r["methods"]) == set(bacsim.read_run(run_dir).methods)
    for cells in r["methods"].values():
        assert all(c["verdict"] == "identical" and c["mean_a_rad"] == c["mean_b_rad"] for c in cells)


def test_summarize_rewrites_the_same_summary(run_dir):
    before = open(os.path.join(run_dir, "summary.json"), "rb").read()
    s = bacsim.summarize(run_dir)
    assert s["tracks_total"] == 4
    assert open(os.path.join(run_dir, "summary.json"), "rb").read() == before


def test_bad_folder_is_named(tmp_path):
    with pytest.raises(Exception, match=str(tmp_path)):
        bacsim.read_run(str(tmp_path))


def test_docs_example_runs(run_dir, tmp_path):
    with open(os.path.join(os.environ["BACSIM_SOURCE_DIR"], "docs", "python.md")) as f:
        blocks = re.findall(r"```python\n(.*?)```", f.read(), re.S)
    assert len(blocks) == 1, "docs/python.md holds one example"
    script = tmp_path / "example.py"
    script.write_text(blocks[0])
    p = subprocess.run([sys.executable, str(script), run_dir], capture_output=True, text=True, timeout=120)
    assert p.returncode == 0, p.stdout + p.stderr
    assert "bac" in p.stdout and "ave" in p.stdout
