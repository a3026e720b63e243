"""The survey reduction and the estimators' response from Python (accelid/gravity/, evaluate/response.hpp)."""
import math

import numpy as np
import pytest

import accelid


def test_normal_gravity_usual_values_and_vectorised():
    # TR8350.2's printed values, to one unit of their last digit (1e-10 m/s2).
    assert abs(accelid.normal_gravity(0.0) - 9.7803253359) <= 1e-10
    assert abs(accelid.normal_gravity(90.0) - 9.8321849378) <= 1e-10
    lat = np.array([0.0, 45.0, 90.0])
    g = accelid.normal_gravity(lat)
    assert g.shape == (3,)
    assert np.all(np.abs(g - np.array([accelid.normal_gravity(x) for x in lat])) == 0.0)
    # free air: the exact one is gamma0 - gamma(h); 0.3088 mGal/m at the equator.
    fa = accelid.free_air_correction(0.0, 10.0)
    assert abs(fa - (accelid.normal_gravity(0.0) - accelid.normal_gravity_at_height(0.0, 10.0))) <= 1e-11
    assert abs(fa / accelid.MGAL / 10.0 - 0.30877) <= 1e-4


def test_eotvos_closed_forms():
    assert accelid.eotvos(30.0, 0.0, 0.0, 0.0) == 0.0
    east = accelid.eotvos(0.0, 0.0, 0.0, 10.0) / accelid.MGAL
    assert abs(east - 147.410) <= 1e-3
    west = accelid.eotvos(0.0, 0.0, 0.0, -10.0) / accelid.MGAL
    assert abs((east - west) * accelid.MGAL - 4 * 7.292115e-5 * 10.0) <= 1e-12


def test_differentiator_exact_on_a_quartic():
    t = np.arange(40.0) * 0.5
    x = 0.3 * t**4 - t**3 + 2.0 * t
    d = accelid.differentiate(t, x)
    assert np.max(np.abs(d["second"] - (3.6 * t**2 - 6.0 * t))) <= 1e-7 * np.max(np.abs(x))
    assert accelid.second_derivative_noise_gain() > 0.0


def test_filter_dc_gain_and_symmetry():
    w = accelid.filter_taps("blackman:240", 1.0)
    assert len(w) == 241
    assert abs(w.sum() - 1.0) <= 1e-13
    assert np.array_equal(w, w[::-1])
    with pytest.raises(ValueError, match="filter"):
        accelid.filter_taps("boxcar:3", 1.0)


def test_reduce_gravity_recovers_a_constant_anomaly():
    # A ship at rest on 1 m of 9 s swell over a 10 mGal anomaly.
    t = np.arange(0.0, 900.0, 0.5)
    w = 2 * math.pi / 9.0
    h = np.sin(w * t)
    f = accelid.normal_gravity_at_height(45.0, h) + 10.0 * accelid.MGAL - w * w * np.sin(w * t)
    nav = {"t": t[::2], "lat": np.full(t[::2].shape, 45.0), "lon": np.full(t[::2].shape, 10.0), "h": h[::2]}
    r = accelid.reduce_gravity(t, f, nav=nav, filter="blackman:240")
    ok = np.array([s == "ok" for s in r["status"]])
    assert ok.sum() > 1000
    assert np.max(np.abs(r["anomaly"][ok] / accelid.MGAL - 10.0)) <= 0.05
    assert np.max(np.abs(r["eotvos"][ok])) <= 1e-12  # differentiated constant positions: rounding only
    assert abs(r["half_wavelength"]) <= 1e-6  # at rest


def test_reduce_gravity_reads_each_row_at_its_time_reference():
    # The same swell record stamped 40 s late: with estimator_delay=40 the rows are reduced at t - 40 and the
    # anomaly comes back as from the punctual record, row for row.
    t = np.arange(0.0, 900.0, 0.5)
    w = 2 * math.pi / 9.0
    h = np.sin(w * t)
    f = accelid.normal_gravity_at_height(45.0, h) + 10.0 * accelid.MGAL - w * w * np.sin(w * t)
    nav = {"t": t[::2], "lat": np.full(t[::2].shape, 45.0), "lon": np.full(t[::2].shape, 10.0), "h": h[::2]}
    base = accelid.reduce_gravity(t, f, nav=nav, filter="blackman:60")
    late = accelid.reduce_gravity(t + 40.0, f, nav=nav, filter="blackman:60", estimator_delay=40.0)
    assert np.allclose(late["time"], t)
    ok = np.array([s == "ok" for s in base["status"]])
    assert ok.sum() > 1000
    assert np.max(np.abs(late["anomaly"][ok] - base["anomaly"][ok])) <= 1e-9 * accelid.MGAL


def test_measure_response_lsq_settles_within_its_window():
    s = accelid.Scenario.default()
    r = accelid.measure_response(s, "lsq", runs=1, after=300.0)
    assert abs(r["final_value"] - 1.0) <= 1e-8
    assert 0.0 < r["step_delay"] < 125.7
    assert r["f_3db"] < r["f_6db"]
    # the mean delay is the impulse response's centroid: summed by parts, t_0 + sum (1 - s_k) (t_(k+1) - t_k)
    t, step = r["t"], r["step_response"]
    assert r["mean_delay"] == pytest.approx(t[0] + np.sum((1.0 - step[:-1]) * np.diff(t)), rel=1e-9)
    assert 0.0 < r["mean_delay"] < 125.7


def test_simulate_survey_matches_the_cli_and_gives_back_the_filtered_anomaly(tmp_path):
    s = accelid.Scenario.survey()
    s.duration = 600.0
    r = accelid.simulate_survey(s, seed=3)
    assert set(r) >= {"t", "alpha", "accel_true", "lat", "lon", "h", "anomaly_true", "specific_force_true"}
    # the record's truth is the specific force of the navigation's truth (both mGal), both ways
    assert np.max(np.abs(r["accel_true"] - r["specific_force_true"])) <= 1e-9 * np.max(r["accel_true"])
    # f = gamma(lat, h) + anomaly + h'' - E
    gamma = accelid.normal_gravity_at_height(r["lat"], r["h"]) / 1e-5
    back = r["specific_force_true"] - gamma - r["vert_accel_true"] + r["eotvos_true"]
    assert np.max(np.abs(back - r["anomaly_true"])) <= 1e-6


def test_evaluate_survey_equals_the_cli_and_chooses_the_smoothing_from_the_resolution(cli):
    """accelid.evaluate_survey is `accelid evaluate --scenario survey`: the same numbers (the CLI prints them in
    their shortest form, so they are compared to the printed digits), each method's smoothing from the filter."""
    import subprocess

    s = accelid.Scenario.survey()
    s.duration = 1800.0
    py = accelid.evaluate_survey(s, "lsq,kalman", runs=2, base_seed=5, settings={"duration": 1800.0})
    text = subprocess.run(
        [cli, "evaluate", "--scenario", "survey", "--methods", "lsq,kalman", "--runs", "2", "--seed", "5",
         "--set", "duration=1800"], check=True, capture_output=True, text=True).stdout
    rows = {line.split("|")[1].strip(): line.split("|")[2:-1] for line in text.splitlines()
            if line.startswith("| lsq") or line.startswith("| kalman")}
    assert set(rows) == {"lsq", "kalman"} == set(py["methods"])
    for name, cells in rows.items():
        m = py["methods"][name]
        for cell, value in zip(cells, [m["rmse"], m["reference_rmse"], m["ratio"], m["ratio_std"]]):
            printed = float(cell)
            digits = len(cell.strip().replace("-", "").replace(".", "").lstrip("0").split("e")[0])
            assert abs(value - printed) <= 0.5 * 10 ** (math.floor(math.log10(abs(printed))) - digits + 1)
        assert int(cells[-1]) == m["rows"]
    assert py["filter"] in text and py["window_periods"] >= 1.0
    # the kalman q_r is the boxcar's spread (survey_kalman_q_r): q_r = 12 sigma^2 / W^2, W the window in samples
    window_samples = py["window_periods"] * s.assumed_parameters().period() / s.dt
    assert py["kalman_q_r"] == pytest.approx(12.0 * s.sigma**2 / window_samples**2, rel=1e-9)
