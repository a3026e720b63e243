"""Jittered time stamps from Python (docs/time-stamps.md): KalmanFilter.run(alpha, t) and AdaptiveEkf.run(alpha, t)
equal `accelid estimate`
on the same record bit for bit (the CSV round-trips exactly and both call the same timed step), and
SampleClock applies the CLI's --time-jitter rules."""

import numpy as np
import pytest

import accelid
from test_cli_equality import read_estimates, run


def jittered_scenario():
    s = accelid.Scenario.default()
    s.time_jitter = 0.03
    s.duration = 200.0
    return s


def test_kalman_on_actual_times_equals_the_cli(cli, tmp_path):
    s = jittered_scenario()
    record = accelid.simulate(s, seed=7)
    csv = tmp_path / "jitter.csv"
    run(cli, "simulate", "--seed", 7, "--set", "time_jitter=0.03", "--duration", 200, "-o", csv)
    out = tmp_path / "est.csv"
    run(cli, "estimate", "--quiet", "--method", "kalman", "--omega0", 0.1, "--xi", 0.005, csv, "-o", out)
    cli_out = read_estimates(out)
    kalman = accelid.KalmanFilter(s.assumed_parameters(), sigma=1.0)
    py_out = kalman.run(record["alpha"], record["t"])
    for name in ("alpha_p", "alpha_s", "alpha_p_std", "nis"):
        np.testing.assert_array_equal(cli_out[name], py_out[name], err_msg=name)
    # On the nominal grid the numbers differ (the steps are not the nominal 0.1 s).
    nominal = accelid.KalmanFilter(s.assumed_parameters(), sigma=1.0).run(record["alpha"])
    assert not np.array_equal(nominal["alpha_p"], py_out["alpha_p"])


def test_adaptive_on_actual_times_equals_the_cli(cli, tmp_path):
    s = jittered_scenario()
    record = accelid.simulate(s, seed=8)
    csv = tmp_path / "jitter.csv"
    run(cli, "simulate", "--seed", 8, "--set", "time_jitter=0.03", "--duration", 200, "-o", csv)
    out = tmp_path / "est.csv"
    run(cli, "estimate", "--quiet", "--method", "adaptive", "--omega0", 0.1, "--xi", 0.005, csv, "-o", out)
    cli_out = read_estimates(out)
    py_out = accelid.AdaptiveEkf(s.assumed_parameters()).run(record["alpha"], record["t"])
    for name in ("alpha_p", "alpha_s", "alpha_p_std", "omega0", "xi"):
        np.testing.assert_array_equal(cli_out[name], py_out[name], err_msg=name)
    nominal = accelid.AdaptiveEkf(s.assumed_parameters()).run(record["alpha"])
    assert not np.array_equal(nominal["alpha_p"], py_out["alpha_p"])


def test_timed_step_arguments_are_checked():
    p = accelid.OscillatorParameters(omega0=0.1, xi=0.005, dt=0.1)
    kalman = accelid.KalmanFilter(p, sigma=1.0)
    with pytest.raises(ValueError, match="t: 2 time stamps for 3 samples"):
        kalman.run(np.zeros(3), np.array([0.0, 0.1]))
    with pytest.raises(ValueError, match="time must be finite and increase"):
        kalman.run(np.zeros(3), np.array([0.0, 0.1, 0.1]))
    with pytest.raises(ValueError, match="dt: must be finite and > 0"):
        kalman.step(1.0, -0.1)
    assert kalman.step(1.0, 0.1).status == kalman.step(1.0, 0.1).status  # a timed step of the nominal dt


def test_sample_clock_has_the_cli_rules():
    assert accelid.DEFAULT_TIME_JITTER == 0.25
    clock = accelid.SampleClock(dt=0.1)
    assert clock.advance(0.0) == 0
    assert clock.advance(0.103) == 0
    assert clock.advance(0.41) == 2  # a gap of 3 intervals with jitter: two missing samples
    with pytest.raises(ValueError, match="irregular sampling"):
        clock.advance(0.41 + 0.14)
    strict = accelid.SampleClock(dt=0.1, time_jitter=0.0)
    strict.advance(0.0)
    with pytest.raises(ValueError, match="irregular sampling"):
        strict.advance(0.103)
    with pytest.raises(ValueError, match="time_jitter"):
        accelid.SampleClock(time_jitter=0.5)
