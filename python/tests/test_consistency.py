"""The consistency test through the bindings: the model_mismatch status, the alarm_rate and consistency_window
keywords of every estimator (tests/consistency_monitor_test.cpp and tests/cli_consistency_test.cpp in C++)."""

import math

import numpy as np
import pytest

import accelid

STABLE = accelid.OscillatorParameters(omega0=0.1, xi=0.005, dt=0.1)
MISMATCH = int(accelid.Status.MODEL_MISMATCH)


def free_motion(omega0, n, rng, sigma=1.0):
    t = np.arange(n) * STABLE.dt
    w = math.sqrt(omega0 ** 2 - STABLE.xi ** 2)
    return 100.0 + 1800.0 * np.exp(-STABLE.xi * t) * np.sin(w * t + 0.7) + sigma * rng.standard_normal(n)


def test_model_mismatch_is_status_six():
    assert MISMATCH == 6
    assert accelid.STATUS_NAMES[MISMATCH] == "model_mismatch"
    assert len(accelid.STATUS_NAMES) == 7


@pytest.mark.parametrize("make", [
    lambda **kw: accelid.KalmanFilter(STABLE, sigma=1.0, **kw),
    lambda **kw: accelid.SlidingLsq(STABLE, window=1257, sigma=1.0, **kw),
    lambda **kw: accelid.Adaline(nominal=STABLE, window=1257, sigma=1.0, **kw),
])
def test_linear_estimators_flag_a_wrong_omega0_and_not_the_right_one(make, seed_for):
    # The data's w0 is 5 % above the estimators' 0.1 rad/s: the one-period residual is tens of sigma.
    rng = np.random.default_rng(seed_for(1801))
    wrong = make().run(free_motion(0.105, 3000, rng))["status"]
    assert np.mean(wrong[1500:] == MISMATCH) > 0.9
    right = make().run(free_motion(0.1, 3000, rng))["status"]
    assert np.sum(right == MISMATCH) <= 3   # expected 0.3 rows at the default rate 1e-4
    off = make(alarm_rate=0.0).run(free_motion(0.105, 3000, rng))["status"]
    assert not np.any(off == MISMATCH)


def test_lsq_reports_the_normalised_prediction_error_as_nis(seed_for):
    rng = np.random.default_rng(seed_for(1802))
    out = accelid.SlidingLsq(STABLE, window=1257, sigma=1.0).run(free_motion(0.1, 20000, rng))
    nis = out["nis"][~np.isnan(out["nis"])]
    # chi^2(1) values: mean 1 within 5 standard errors (sqrt(2 / n), correlation O(1/K) neglected).
    assert abs(nis.mean() - 1.0) < 5.0 * math.sqrt(2.0 / nis.size)


def test_alarm_rate_is_validated_naming_the_field():
    with pytest.raises(ValueError, match="alarm_rate"):
        accelid.KalmanFilter(STABLE, alarm_rate=0.7)
    with pytest.raises(ValueError, match="consistency_window"):
        accelid.SlidingLsq(STABLE, window=100, consistency_window=-1)
    opts = accelid.AdaptiveEkfOptions(alarm_rate=1e-3, consistency_window=50)
    assert opts.alarm_rate == 1e-3 and opts.consistency_window == 50
    assert accelid.KalmanFilterOptions().gate_recovery == 10


def test_correlated_noise_is_model_mismatch_and_white_noise_is_not(seed_for):
    # The whiteness test: AR(1) noise of 1" (tau 5 s) on 1" white makes the innovations correlated, which the
    # white-noise std does not account for (noise_model="white"); a white record stays ok.
    for ar1, expect_ok in ((0.0, True), (1.0, False)):
        s = accelid.Scenario.default()
        s.ar1_sigma = ar1
        record = accelid.simulate(s, seed_for(2703))
        status = accelid.KalmanFilter(STABLE, sigma=1.0, noise_model="white").run(record["alpha"])["status"]
        ok = np.mean(status == int(accelid.Status.OK))
        assert (ok > 0.75) if expect_ok else (ok < 0.1), (ar1, ok)


def test_evaluate_reports_the_honesty_of_ok_rows(seed_for):
    s = accelid.Scenario.default()
    s.duration = 200.0
    r = accelid.evaluate(s, "kalman", runs=3, base_seed=seed_for(11))
    m = r["methods"]["kalman"] if isinstance(r["methods"], dict) else r["methods"][0]
    assert 0.9 < m["ok_share"] <= 1.0
    assert 0.0 <= m["ok_beyond_3_std"] < 0.05
    assert m["z_var"] > 0 and m["z_var_bound"] >= 0
