"""bacsim from Python: the fusion core (AVE, BAC, the hybrids, online BAC, the estimator registry)
on numpy arrays, and run folders as numpy arrays or pandas frames.

Rates are stacked per sample as [imu0 x, y, z, imu1 x, y, z, ...] [rad/s]; biases are N x 3;
rotations are 3 x 3 (stacks K x 3 x 3); IMUs are numbered imu0, imu1, ... as everywhere in bacsim.
"""
from ._bacsim import (  # noqa: F401
    BacChoice,
    GyroCalibration,
    LinearFusion,
    OnlineBac,
    ave,
    bac,
    choose_best_axes,
    compare,
    estimator,
    method_names,
    mse_weighted,
    pruned_axes,
    read_recording,
    read_result_folder,
    recording_formats,
    registered_estimators,
    run_info,
    single,
    so3_exp,
    so3_log,
    summarize,
    summary_of,
    weighted_axes,
    window_axis_mse,
    window_mse_noise_se,
)
from ._bacsim import __version__  # noqa: F401
from .runs import Run, read_run  # noqa: F401
