"""The Monte Carlo evaluation through the bindings (mirrors tests/evaluate_monte_carlo_test.cpp and
tests/evaluate_sweep_test.cpp)."""

import math

import numpy as np
import pytest

import accelid


def short_scenario():
    s = accelid.Scenario.default()
    s.dt, s.duration, s.amplitude_deg = 1.0, 126.0, 0.05
    return s


def test_least_squares_rmse_is_the_cramer_rao_bound(seed_for):
    # EvaluateMonteCarlo.LeastSquaresRmseIsTheCramerRaoBound: one estimate per run (the span is the last sample)
    # from a window of exactly the CRLB reference length K = 126 (dt = 1 s, 2 periods), so the N errors are
    # independent N(0, s^2), s the bound (LS is efficient for the linear Gaussian model). N RMSE^2 / s^2 ~
    # chi^2_N, so RMSE / s = 1 +- 1 / sqrt(2N) (delta method) and the mean error is N(0, s^2 / N). Both at 4 sd
    # (false alarm 6e-5 each); N = 600 makes the ratio 1 +- 0.115.
    seed = seed_for(20240601)
    s = short_scenario()
    runs = 600
    r = accelid.evaluate(s, ["lsq"], runs=runs, base_seed=seed, threads=2, span_begin=s.duration,
                         span_end=s.duration, keep_curves=False)
    assert r["crlb"].window == 126 and r["window"] == 126
    lsq = r["methods"]["lsq"]
    assert lsq["alpha_p"]["count"] == runs
    print(f"LSQ RMSE / CRLB = {lsq['crlb_ratio_known']:.4f} over {runs} runs (1 +- {4 / math.sqrt(2 * runs):.4f})")
    assert abs(lsq["crlb_ratio_known"] - 1.0) <= 4.0 / math.sqrt(2.0 * runs)
    assert abs(lsq["alpha_p"]["bias"]) <= 4.0 * r["crlb"].known / math.sqrt(runs)
    assert lsq["crlb_ratio_unknown"] < lsq["crlb_ratio_known"]
    assert lsq["alpha_p"]["rmse"] == pytest.approx(lsq["crlb_ratio_known"] * r["crlb"].known, rel=1e-12)


def test_results_are_identical_for_any_thread_count_and_keep_the_curves(seed_for):
    seed = seed_for(77)
    s = short_scenario()
    s.duration = 300.0
    one = accelid.evaluate(s, "kalman,lsq", runs=4, base_seed=seed, threads=1)
    two = accelid.evaluate(s, ["kalman", "lsq"], runs=4, base_seed=seed, threads=2)
    for name in ("kalman", "lsq"):
        for key in ("run0_alpha_p", "ensemble_rmse", "ensemble_bias"):
            np.testing.assert_array_equal(one["methods"][name][key], two["methods"][name][key])
        assert one["methods"][name]["alpha_p"] == two["methods"][name]["alpha_p"]
    # Run 0 is the record of seed base_seed, and its curve is what the estimator gives on it.
    record = accelid.simulate(s, seed)
    np.testing.assert_array_equal(one["alpha"], record["alpha"])
    np.testing.assert_array_equal(one["alpha_p_true"], record["alpha_p_true"])
    assert len(one["t"]) == len(one["methods"]["lsq"]["ensemble_rmse"]) == s.sample_count()
    assert "| lsq |" in one["table"]
    with pytest.raises(ValueError, match="runs"):
        accelid.evaluate(s, "lsq", runs=0)
    with pytest.raises(ValueError, match="methods"):
        accelid.evaluate(s, "lsq,telepathy")
    with pytest.raises(TypeError, match="unknown field 'rums'"):
        accelid.evaluate(s, "lsq", rums=3)


def test_mismatch_sweep_biases_the_non_adaptive_methods(seed_for):
    # docs/theory.md 3.4: an assumed w0 off by eps biases LSQ by up to |eps| A(t) (A(0) = 0.5 deg = 1800", decaying
    # as e^{-xi t}; tens of arcseconds at 5 %), far above the noise (CRLB ~0.1" at dt = 1 s) that is all
    # that is left at eps = 0.
    seed = seed_for(5)
    s = accelid.Scenario.default()
    s.dt, s.duration = 1.0, 400.0
    r = accelid.sweep(s, "omega0_error=-0.05:0.05:3", ["lsq"], runs=2, base_seed=seed)
    np.testing.assert_array_equal(r["values"], [-0.05, 0.0, 0.05])
    np.testing.assert_array_equal(r["axis"], [-5.0, 0.0, 5.0])
    rmse = r["methods"]["lsq"]["rmse"]
    print(f"LSQ RMSE at -5, 0, +5 %: {rmse}")
    assert rmse[0] > 100 * rmse[1] and rmse[2] > 100 * rmse[1]
    assert r["crlb_known"][1] > 0 and "assumed w0 error" in r["axis_label"]
    with pytest.raises(ValueError, match="spec"):
        accelid.sweep(s, "omega0_error=1:2", ["lsq"])


def test_settings_take_every_evaluation_key():
    s = short_scenario()
    r = accelid.evaluate(s, ["lsq"], runs=1, settings={"window_periods": 1.0, "sigma": 0.5}, keep_curves=False)
    assert r["window"] == 63 and r["sigma"] == 0.5
    with pytest.raises(ValueError, match="omega0_error"):
        accelid.evaluate(s, ["lsq"], runs=1, settings={"omega0_error": -2.0})
    stats = accelid.error_stats(np.array([1.0, np.nan, 3.0]), np.array([0.0, 0.0, 0.0]))
    assert (stats["count"], stats["missing"], stats["bias"], stats["max"]) == (2, 1, 2.0, 3.0)
    t = np.arange(10.0)
    assert accelid.settling_time(t, np.array([5, 5, 5, 1, 1, 1, 1, 1, 1, 1.0]), 2.0, 0.0, 9.0) == 3.0


def test_checkpoint_resumes_to_the_same_result_and_refuses_other_options(tmp_path, seed_for):
    # As `accelid evaluate --checkpoint FILE` (tests/cli_campaign_test.cpp): a campaign cut after two runs and
    # resumed gives the uninterrupted numbers; a checkpoint of another seed is refused naming the setting.
    seed = seed_for(5)
    s = short_scenario()
    path = tmp_path / "campaign.ckpt"
    whole = accelid.evaluate(s, "kalman,lsq", runs=5, base_seed=seed)
    first = accelid.evaluate(s, "kalman,lsq", runs=5, base_seed=seed, checkpoint=str(path))
    lines = path.read_text().split("\n")
    header = lines.index("end-of-header") + 1
    path.write_text("\n".join(lines[:header + 2]) + "\n" + lines[header + 2][:50])  # killed inside the third run
    resumed = accelid.evaluate(s, "kalman,lsq", runs=5, base_seed=seed, checkpoint=str(path))
    for r in (first, resumed):
        for name in ("kalman", "lsq"):
            assert r["methods"][name]["alpha_p"] == whole["methods"][name]["alpha_p"]
            np.testing.assert_array_equal(r["methods"][name]["ensemble_rmse"], whole["methods"][name]["ensemble_rmse"])
    assert sum(1 for line in path.read_text().split("\n") if line.startswith("run ")) == 5
    with pytest.raises(ValueError, match=f"seed = {seed} there, {seed + 1} here"):
        accelid.evaluate(s, "kalman,lsq", runs=5, base_seed=seed + 1, checkpoint=str(path))
