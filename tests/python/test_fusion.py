"""The Python module's fusion core against exact answers: AVE of identical gyros, BAC on a noise-free
constant rotation, the hybrids' limits, online BAC against the batch BAC of the same window, the
registry, and errors that name the bad argument. Run by CTest with PYTHONPATH=<build>/python."""
import numpy as np
import pytest

import bacsim

RATE = np.array([0.4, -0.3, 0.7])  # [rad/s] true Master rate


def rig():
    """Three IMUs with known mountings, scale-misalignments and biases."""
    R = [np.eye(3), bacsim.so3_exp([0.05, -0.03, 0.04]), bacsim.so3_exp([-0.04, 0.06, -0.02])]
    C = [np.eye(3), np.array([[1.01, 0, 0], [0.003, 0.98, 0], [-0.002, 0.004, 1.02]]),
         np.array([[0.99, 0, 0], [0.001, 1.02, 0], [0.003, -0.002, 0.97]])]
    b = np.array([[1e-3, 0, 0], [0, -2e-3, 0], [0, 0, 5e-4]])
    return [bacsim.GyroCalibration(C[i], R[i]) for i in range(3)], b


def measured(calibs, b, w_m, extra_bias=None):
    """What the IMUs measure of the Master rate w_m: w~_i = C_i^-1 (R_i_m w_m + b_i)."""
    extra = np.zeros((len(calibs), 3)) if extra_bias is None else extra_bias
    return np.concatenate([np.linalg.solve(c.C, c.R_m_i.T @ w_m + b[i] + extra[i]) for i, c in enumerate(calibs)])


def test_ave_of_identical_gyros_is_the_input():
    calibs = [bacsim.GyroCalibration() for _ in range(3)]
    w = np.array([[0.1, -0.2, 0.3], [1.5, 0.0, -0.7]])
    f = bacsim.ave(calibs, np.zeros((3, 3)))
    assert f.M.shape == (3, 9)
    np.testing.assert_array_equal(f.apply(np.tile(w, (1, 3))), w)
    np.testing.assert_array_equal(f.apply(np.tile(w[0], 3)), w[0])


def test_every_estimator_exact_on_a_noise_free_constant_rotation():
    calibs, b = rig()
    w = measured(calibs, b, RATE)
    mse = np.array([[3e-6, 1e-6, 2e-6], [1e-6, 4e-6, 1e-6], [2e-6, 2e-6, 0.5e-6]])
    choice = bacsim.choose_best_axes(mse, calibs)
    assert choice.imu_of_axis == [1, 0, 2] and not choice.fallback
    for f in [bacsim.ave(calibs, b), bacsim.bac(choice, calibs, b), bacsim.single(calibs, b, 2),
              bacsim.mse_weighted(mse, calibs, b)]:
        np.testing.assert_allclose(f.apply(w), RATE, rtol=0, atol=1e-14, err_msg=f.name)
    # BAC applied over many samples of a constant rotation integrates to it exactly.
    fused = bacsim.bac(choice, calibs, b).apply(np.tile(w, (100, 1)))
    R = np.eye(3)
    for r in fused:
        R = R @ bacsim.so3_exp(r * 0.01)
    np.testing.assert_allclose(bacsim.so3_log(R), RATE * 1.0, atol=1e-12)


def test_bac_uses_only_its_axes_and_weights_reach_ave():
    calibs, b = rig()
    mse = np.array([[1e-6, 4e-6, 4e-6], [4e-6, 1e-6, 4e-6], [4e-6, 4e-6, 1e-6]])
    choice = bacsim.choose_best_axes(mse, calibs)
    # A bias error on an axis BAC does not use leaves BAC's rate unchanged, not AVE's.
    extra = np.array([[0, 0.01, 0.01], [0.01, 0, 0.01], [0.01, 0.01, 0]])
    w = measured(calibs, b, RATE, extra)
    np.testing.assert_allclose(bacsim.bac(choice, calibs, b).apply(w), RATE, atol=1e-14)
    assert np.abs(bacsim.ave(calibs, b).apply(w) - RATE).max() > 1e-3
    eq = bacsim.weighted_axes(np.ones((3, 3)), calibs, b)
    np.testing.assert_allclose(eq.M, bacsim.ave(calibs, b).M, atol=1e-15)


def test_registry_and_estimator_by_name():
    calibs, b = rig()
    names = [n for n, _ in bacsim.registered_estimators()]
    assert names == sorted(names) and {"mse_weighted", "pruned_ave"} <= set(names)
    assert bacsim.method_names(3)[:1] == ["ave"] and set(bacsim.method_names(3)) >= {"bac", "bac2", "oracle", "imu2"}
    mse = np.array([[3e-6, 1e-6, 2e-6], [1e-6, 4e-6, 1e-6], [2e-6, 2e-6, 0.5e-6]])
    w = measured(calibs, b, RATE)
    for name in ("ave", "imu1", "bac", "mse_weighted"):
        f = bacsim.estimator(name, calibs, b, mse)
        np.testing.assert_allclose(f.apply(w), RATE, atol=1e-14, err_msg=name)
    noise_se = np.full((3, 3), 1e-7)
    f = bacsim.estimator("pruned_ave", calibs, b, mse, noise_se)
    np.testing.assert_allclose(f.apply(w), RATE, atol=1e-14)
    with pytest.raises(ValueError, match="estimator 'nope': unknown; known for 3 IMUs: ave, bac, imu0"):
        bacsim.estimator("nope", calibs, b, mse)


def test_bad_shapes_name_the_argument():
    calibs, b = rig()
    with pytest.raises(ValueError, match=r"biases: expected an array of shape \(3, 3\)"):
        bacsim.ave(calibs, np.zeros((2, 3)))
    with pytest.raises(ValueError, match=r"rates: expected shape \(9,\) or \(K, 9\)"):
        bacsim.ave(calibs, b).apply(np.zeros((4, 6)))
    with pytest.raises(ValueError, match="GyroCalibration"):
        bacsim.GyroCalibration(np.array([[1.0, 0.5, 0], [0, 1, 0], [0, 0, 1]]), np.eye(3))


def test_online_bac_equals_batch_bac():
    """Constant true rate, IMU biases the calibration does not know: each IMU drifts at its own
    constant rate; with tracking gain 1 the online trackers restart at every reference frame, so the
    batch window is each IMU integrated over one frame interval from the previous reference."""
    calibs, b = rig()
    true_extra = np.array([[2e-3, -1e-3, 0.5e-3], [0.2e-3, 3e-3, -1e-3], [1e-3, 0.1e-3, 2e-3]])
    w = measured(calibs, b, RATE, true_extra)
    p = 5
    online = bacsim.OnlineBac(calibs, b, bac_window=p)
    t_imu = np.arange(0, 401) / 200.0
    t_ref = 0.013 + np.arange(0, 50) / 30.0
    R_ref = [bacsim.so3_exp(RATE * t) for t in t_ref]
    k = 0
    for j, t in enumerate(t_imu):
        online.add_imu(t, w)
        while k < len(t_ref) and t_ref[k] <= t:
            online.add_reference(t_ref[k], R_ref[k])
            k += 1
    assert online.frames_seen == k and online.window_full
    # Batch: per IMU its Master rate R_m_i (C_i w~_i - b_i), integrated over each frame interval.
    w_m = [c.R_m_i @ (c.C @ w[3 * i:3 * i + 3] - b[i]) for i, c in enumerate(calibs)]
    est = [np.array([R_ref[q - 1] @ bacsim.so3_exp(w_m[i] * (t_ref[q] - t_ref[q - 1])) for q in range(1, k)])
           for i in range(3)]
    mse = bacsim.window_axis_mse(np.array(R_ref[1:k]), est, calibs, p)
    np.testing.assert_allclose(online.window_mse(), mse, rtol=1e-9, atol=1e-12)
    choice = bacsim.choose_best_axes(mse, calibs)
    assert online.choice.imu_of_axis == choice.imu_of_axis
    batch = bacsim.bac(choice, calibs, b)
    np.testing.assert_allclose(online.fusion.M, batch.M, rtol=0, atol=1e-12)
    np.testing.assert_allclose(online.fusion.c, batch.c, rtol=0, atol=1e-12)
    np.testing.assert_allclose(online.rate(), batch.apply(w), rtol=0, atol=1e-12)


def test_online_bac_refuses_bad_order():
    calibs, b = rig()
    online = bacsim.OnlineBac(calibs, b, bac_window=3)
    online.add_imus(np.array([0.0, 0.005]), np.zeros((2, 9)))
    with pytest.raises(ValueError):
        online.add_imu(0.005, np.zeros(9))
    with pytest.raises(ValueError, match="add_imus: expected rates of shape"):
        online.add_imus(np.array([0.01]), np.zeros((1, 6)))
    with pytest.raises(ValueError, match="hold"):
        bacsim.OnlineBac(calibs, b, hold="cubic")
