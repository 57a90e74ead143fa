"""A run folder (`bacsim run --out DIR`, `bacsim evaluate`, ...) as numpy arrays and pandas frames.

The files are read by bacsim's own C++ readers (read_result_folder); this module only arranges
what they return.
"""
import json
import os

import numpy as np

from . import _bacsim


class Run:
    """The tracks of a summarised run folder.

    tracks       list of dicts per track (track, excluded, horizons_s, angle_rad {method: array}, ...)
    methods      the method names, sorted
    horizons_s   the open-loop horizons [s] (the same grid on every included track)
    """

    def __init__(self, path):
        self.path = path
        self.tracks = _bacsim.read_result_folder(path)
        included = [t for t in self.tracks if not t["excluded"]]
        self.methods = sorted({m for t in included for m in t["angle_rad"]})
        self.horizons_s = np.asarray(included[0]["horizons_s"]) if included else np.zeros(0)

    def angles(self, method, include_excluded=False):
        """Errors [rad] of one method: an array tracks x horizons, rows in track order."""
        rows = [t["angle_rad"][method] for t in self.tracks
                if (include_excluded or not t["excluded"]) and method in t["angle_rad"]]
        if not rows:
            raise KeyError("%s: no track has method '%s' (methods: %s)" % (self.path, method, ", ".join(self.methods)))
        return np.vstack(rows)

    def track_numbers(self, include_excluded=False):
        return np.array([t["track"] for t in self.tracks if include_excluded or not t["excluded"]], dtype=int)

    def frame(self):
        """tracks.csv's long format as a pandas DataFrame: track, method, horizon_s, angle_rad."""
        import pandas as pd
        parts = []
        for t in self.tracks:
            for method, a in t["angle_rad"].items():
                parts.append(pd.DataFrame({"track": t["track"], "method": method,
                                           "horizon_s": t["horizons_s"], "angle_rad": a}))
        cols = ["track", "method", "horizon_s", "angle_rad"]
        if not parts:
            return pd.DataFrame(columns=cols)
        return pd.concat(parts, ignore_index=True)[cols].sort_values(["track", "method", "horizon_s"], ignore_index=True)

    def axis_choice(self):
        """axis_choice.csv as a pandas DataFrame: track, axis, bac_imu, oracle_imu, fallback, condition."""
        import pandas as pd
        rows = [{"track": t["track"], "axis": axis, "bac_imu": t["bac_imu"][k], "oracle_imu": t["oracle_imu"][k],
                 "fallback": t["bac_fallback"], "condition": t["bac_condition"]}
                for t in self.tracks for k, axis in enumerate("xyz")]
        return pd.DataFrame(rows, columns=["track", "axis", "bac_imu", "oracle_imu", "fallback", "condition"])

    def summary(self):
        """summary.json as written by the run (a dict)."""
        with open(os.path.join(self.path, "summary.json")) as f:
            return json.load(f)

    def info(self):
        """run.json: identity, scenario, seed, tracks, imus, ..."""
        return _bacsim.run_info(self.path)


def read_run(path):
    """The run folder at path (its tracks.csv, axis_choice.csv and exclusions.csv)."""
    return Run(path)
