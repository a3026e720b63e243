"""The estimators through the bindings: the main cases of tests/kalman_filter_test.cpp, sliding_lsq_test.cpp,
adaline_test.cpp and adaptive_ekf_test.cpp, plus the streaming/vectorised contract of the Python API."""

import math

import numpy as np
import pytest

import accelid

STABLE = accelid.OscillatorParameters(omega0=0.1, xi=0.005, dt=0.1)


def design_matrix(params, window):
    """H = [1, b_C(tau_j), b_S(tau_j)], tau_j = (j - K + 1) dt, in numpy: a second formulation of the basis."""
    tau = (np.arange(window) - window + 1) * params.dt
    w = math.sqrt(params.omega0 ** 2 - params.xi ** 2)
    envelope = np.exp(-params.xi * tau)
    return np.column_stack([np.ones(window), envelope * np.sin(w * tau), envelope * np.cos(w * tau)])


def free_motion(params, n, alpha_p, amplitude, phase, sigma, rng):
    t = np.arange(n) * params.dt
    w = math.sqrt(params.omega0 ** 2 - params.xi ** 2)
    return alpha_p + amplitude * np.exp(-params.xi * t) * np.sin(w * t + phase) + sigma * rng.standard_normal(n)


def test_diffuse_kalman_filter_equals_batch_least_squares(seed_for):
    # docs/theory.md 2.5 / KalmanFilter.DiffuseFilterEqualsBatchLeastSquares: with Q = 0 and a diffuse prior the
    # filter is recursive least squares, so after K samples alpha_P equals the batch LS estimate on them. The
    # diffuse prior's finite variance (1e12 sigma^2) and the Joseph updates' rounding bound the agreement at
    # ~1e-10 relative (kalman_filter.hpp); 1e-9 is the C++ test's tolerance. Checkpoints from a third of a
    # period on (before that the LS problem itself is ill-conditioned).
    rng = np.random.default_rng(seed_for(3001))
    z = free_motion(STABLE, 1257, alpha_p=12.0, amplitude=1500.0, phase=0.9, sigma=1.0, rng=rng)
    for model in ("ode", "precession"):
        kalman = accelid.KalmanFilter(STABLE, model=model, sigma=1.0, diffuse=True)
        out = kalman.run(z)
        assert np.all(out["status"] == int(accelid.Status.OK))
        for k in (200, 629, 1257):
            ls, *_ = np.linalg.lstsq(design_matrix(STABLE, k), z[:k], rcond=None)
            assert abs(out["alpha_p"][k - 1] - ls[0]) <= 1e-9 * abs(ls[0]), (model, k)
            if model == "ode":
                # The paper's constant coefficients, a third formulation: alpha_P = l_P . z.
                l_p = accelid.lsq_coefficients(STABLE, k).rows[0]
                assert abs(out["alpha_p"][k - 1] - l_p @ z[:k]) <= 1e-9 * abs(ls[0]), k


def test_sliding_lsq_equals_the_diffuse_kalman_filter_at_the_first_full_window(seed_for):
    rng = np.random.default_rng(seed_for(2005))
    z = free_motion(STABLE, 1257, alpha_p=12.0, amplitude=1500.0, phase=-0.4, sigma=1.0, rng=rng)
    lsq = accelid.SlidingLsq(STABLE, window=1257).run(z)
    kalman = accelid.KalmanFilter(STABLE, sigma=1.0, diffuse=True).run(z)
    assert lsq["status"][-1] == int(accelid.Status.OK)
    assert np.all(lsq["status"][:-1] == int(accelid.Status.WARMUP)) and np.isnan(lsq["alpha_p"][:-1]).all()
    a = np.array([lsq[c][-1] for c in ("alpha_p", "alpha_c", "alpha_s")])
    b = np.array([kalman[c][-1] for c in ("alpha_p", "alpha_c", "alpha_s")])
    assert np.max(np.abs(a - b)) <= 1e-9 * np.max(np.abs(a))


def test_lsq_monte_carlo_rmse_is_the_cramer_rao_bound(seed_for):
    # SlidingLsq.MonteCarloRmseMatchesTheCramerRaoBound through run(): R windows back to back in one stream, so
    # the output at the end of window r sees exactly window r, and its error l_P . noise_r is N(0, v),
    # v = sigma^2 ||l_P||^2 (the model is linear and the signal fits it). R MSE / v ~ chi^2_R (variance 2R):
    # a 5-sigma bound is |MSE / v - 1| <= 5 sqrt(2 / R) = 0.11 for R = 4000 (false alarm ~6e-7); the mean is
    # N(0, v / R). At K = 40 (0.64 periods, inflation^2 = 2.04) the bound separates the CRLB from sigma^2 / K.
    params = accelid.OscillatorParameters(omega0=0.1, xi=0.005, dt=1.0)
    sigma, runs = 1.0, 4000
    mse_bound = 5.0 * math.sqrt(2.0 / runs)
    for window in (40, 94):
        rng = np.random.default_rng(seed_for(4004) + window)
        # The stream joins independent windows, which no one record of the model explains: the consistency
        # test (rightly) flags the joins, so it is off here; this test is about the estimate.
        lsq = accelid.SlidingLsq(params, window=window, sigma=sigma, alarm_rate=0.0)
        crlb = accelid.lsq_crlb(lsq.coefficients, sigma)
        if window == 40:
            assert accelid.lsq_inflation(lsq.coefficients) ** 2 - 1.0 > 2.0 * mse_bound
        h = accelid.lsq_design_matrix(params, window)
        truth = np.column_stack([np.full(runs, 100.0), rng.uniform(-1800, 1800, (runs, 2))])
        stream = (truth @ h.T + sigma * rng.standard_normal((runs, window))).ravel()
        out = lsq.run(stream)
        ends = np.arange(window - 1, runs * window, window)
        assert np.all(out["status"][ends] == int(accelid.Status.OK))
        assert np.all(out["alpha_p_std"][ends] == crlb)
        errors = out["alpha_p"][ends] - 100.0
        ratio = np.mean(errors ** 2) / crlb ** 2
        print(f"K = {window}: RMSE / CRLB = {math.sqrt(ratio):.4f} (MSE ratio 1 +- {mse_bound:.3f})")
        assert abs(ratio - 1.0) <= mse_bound
        assert abs(np.mean(errors)) <= 5.0 * crlb / math.sqrt(runs)


def test_run_equals_step_and_keeps_the_state_between_calls(seed_for):
    rng = np.random.default_rng(seed_for(11))
    z = free_motion(STABLE, 3000, 5.0, 900.0, 0.3, 1.0, rng)
    z[1500:1510] = np.nan  # a gap: predicted through, status GAP
    for make in (lambda: accelid.KalmanFilter(STABLE, sigma=1.0),
                 lambda: accelid.SlidingLsq(STABLE, window=1257, sigma=1.0),
                 lambda: accelid.Adaline(nominal=STABLE, window=1257, sigma=1.0)):
        whole = make().run(z)
        stepped = make()
        estimates = [stepped.step(x) for x in z]
        np.testing.assert_array_equal(whole["alpha_p"], [e.alpha_p for e in estimates])
        np.testing.assert_array_equal(whole["status"], [int(e.status) for e in estimates])
        chunked = make()
        first, second = chunked.run(z[:1000]), chunked.run(z[1000:])
        for column in whole:
            np.testing.assert_array_equal(whole[column], np.concatenate([first[column], second[column]]))
        assert whole["status"][1505] == int(accelid.Status.GAP)
        assert set(whole) == {"alpha_p", "alpha_c", "alpha_s", "alpha_p_std", "nis", "status"}
        assert whole["status"].dtype == np.uint8
    # Any array-like input is accepted; a non-1-D one is a ValueError naming the argument.
    k = accelid.KalmanFilter(STABLE)
    assert k.run([1.0, 2.0, 3.0])["alpha_p"].shape == (3,)
    with pytest.raises(ValueError, match="alpha: expected a 1-D array"):
        k.run(np.zeros((2, 2)))


def test_adaline_with_least_squares_weights_is_the_sliding_lsq(seed_for):
    # adaline.hpp: with L equal to the LS rows the ADALINE is the paper's constant-coefficient estimator. The
    # ADALINE takes three dot products of the rows with the window, the LSQ's direct form the same linear map as a
    # sum, two dot products with an orthonormal basis and a 3 x 3 map (sliding_lsq.hpp): equal to ~K eps.
    rng = np.random.default_rng(seed_for(21))
    z = free_motion(STABLE, 2000, 50.0, 1800.0, 1.2, 1.0, rng)
    adaline = accelid.Adaline(nominal=STABLE, window=1257, sigma=1.0)
    np.testing.assert_array_equal(adaline.weights, accelid.initial_weights(STABLE, 1257))
    a = adaline.run(z)
    b = accelid.SlidingLsq(STABLE, window=1257, sigma=1.0).run(z)
    np.testing.assert_array_equal(a["status"], b["status"])
    ok = a["status"] == int(accelid.Status.OK)
    for column in ("alpha_p", "alpha_c", "alpha_s"):
        assert np.max(np.abs(a[column][ok] - b[column][ok])) <= 1e-12 * 1800.0
    np.testing.assert_allclose(a["alpha_p_std"][ok], b["alpha_p_std"][ok], rtol=1e-12)


def test_adaptive_filter_identifies_omega0_from_a_two_percent_wrong_guess(seed_for):
    # adaptive_ekf_test: the filter's w0 is consistent with its own std. One record, a 5-std bound
    # (false alarm 6e-7), and the std itself must be far below the 2 % error of the first guess.
    seed = seed_for(31)
    s = accelid.Scenario.default()
    record = accelid.simulate(s, seed)
    guess = accelid.OscillatorParameters(omega0=0.098, xi=0.005, dt=s.dt)
    ekf = accelid.AdaptiveEkf(guess, noise_std=s.sigma)
    out = ekf.run(record["alpha"])
    assert {"omega0", "omega0_std", "xi", "xi_std"} <= set(out)
    assert out["status"][0] == int(accelid.Status.WARMUP) and ekf.started
    w, w_std = out["omega0"][-1], out["omega0_std"][-1]
    print(f"w0 = {w:.7f} +- {w_std:.2g} rad/s (true 0.1)")
    assert w_std < 1e-4 * 0.1
    assert abs(w - 0.1) <= 5.0 * w_std
    # P_k|N <= P_k|k holds for the smoother's own model: compare with the growing memory's filter (with the
    # finite memory the filter reports the finite-memory std instead, docs/tracking.md).
    smoother = accelid.AdaptiveSmoother(guess, noise_std=s.sigma, memory_whole=True).run(record["alpha"])
    filtered, smoothed = smoother["filtered"], smoother["smoothed"]
    both = np.isfinite(filtered["alpha_p_std"]) & np.isfinite(smoothed["alpha_p_std"])
    assert both.sum() > len(record["t"]) // 2
    # adaptive_smoother.hpp: P_k|N <= P_k|k, the smoother never reports a larger variance than the filter.
    assert np.all(smoothed["alpha_p_std"][both] <= filtered["alpha_p_std"][both] * (1 + 1e-9))


def test_timed_step_takes_any_dt_without_aborting():
    # adaptive_ekf.hpp, "Timed steps": a time-stamp glitch of 3e8 s (which once overflowed the sub-step count
    # inside noexcept code and aborted the interpreter) restarts the start-up; dt <= 0 or NaN is a ValueError.
    s = accelid.Scenario.default()
    record = accelid.simulate(s, 7)
    guess = accelid.OscillatorParameters(omega0=0.098, xi=0.006, dt=s.dt)
    ekf = accelid.AdaptiveEkf(guess)
    ekf.run(record["alpha"])
    assert ekf.started and not ekf.params_held
    assert ekf.step(100.0, 3e8).status == accelid.Status.WARMUP
    assert not ekf.started and ekf.long_gaps == 1 and ekf.max_bridged_step == pytest.approx(1000.0)
    for dt in (1e5, 1e300):  # before the start: the sample joins the start-up
        assert ekf.step(100.0, dt).status == accelid.Status.WARMUP
    for dt in (0.0, -1.0, float("nan")):
        with pytest.raises(ValueError, match="dt"):
            ekf.step(100.0, dt)
    kalman = accelid.KalmanFilter(accelid.OscillatorParameters(omega0=0.1, xi=0.005, dt=s.dt), sigma=1.0)
    kalman.run(record["alpha"][:100])
    for dt in (3e8, 1e300, 5e-324):
        kalman.step(100.0, dt)  # a status, never an abort


def test_bad_options_raise_value_error_naming_the_field():
    with pytest.raises(ValueError, match="sigma"):
        accelid.KalmanFilter(STABLE, sigma=-1.0)
    with pytest.raises(ValueError, match="model"):
        accelid.KalmanFilter(STABLE, model="telepathy")
    with pytest.raises(ValueError, match="phi = 'series:99'"):
        accelid.KalmanFilter(STABLE, phi="series:99")
    with pytest.raises(ValueError, match="window"):
        accelid.SlidingLsq(STABLE, window=2)
    with pytest.raises(ValueError, match="gamma"):
        accelid.Adaline(nominal=STABLE, window=100, gamma=1.5)
    with pytest.raises(ValueError, match="startup_periods"):
        accelid.AdaptiveEkf(STABLE, startup_periods=0.1)
    with pytest.raises(TypeError, match="unknown field 'sigmaa'"):
        accelid.KalmanFilter(STABLE, sigmaa=1.0)
    with pytest.raises(ValueError, match="weights"):
        accelid.Adaline(nominal=STABLE, window=10, weights=np.full((3, 10), np.nan))


def test_options_objects_mirror_the_cpp_fields():
    o = accelid.KalmanFilterOptions(model="precession", phi="series:4", q_r=1e-4)
    assert (o.model, o.phi, o.q_r, o.diffuse) == ("precession", "series:4", 1e-4, False)
    assert math.isnan(o.sigma)
    resolved = o.resolved(STABLE)
    assert resolved.sigma == 1.0 and resolved.a_max == 1800.0
    k = accelid.KalmanFilter(STABLE, o, gate_chi2=29.7)
    assert k.options.gate_chi2 == 29.7 and k.options.model == "precession" and k.options.sigma == 1.0
    assert accelid.KalmanFilter.Options is accelid.KalmanFilterOptions
    assert "q_r=0.0001" in repr(o)
    ekf = accelid.AdaptiveEkfOptions(alpha_p_walk=0.4)
    ekf.fit.search_step = 0.02
    assert ekf.fit.search_step == 0.02 and ekf.to_dict()["alpha_p_walk"] == 0.4


def test_method_factory_builds_the_evaluated_estimators():
    s = accelid.Scenario.default()
    s.duration = 60.0
    factory = accelid.MethodFactory(s, ["kalman", "lsq"])
    assert factory.methods == ["kalman", "lsq"] and factory.window == 1258  # 2 damped periods
    record = accelid.simulate(s, 3)
    kalman = factory.make("kalman")
    assert kalman.name == "kalman"
    out = kalman.run(record["alpha"])
    a_max = s.amplitude_deg * 3600.0
    direct = accelid.KalmanFilter(s.assumed_parameters(), sigma=s.sigma, a_max=a_max).run(record["alpha"])
    np.testing.assert_array_equal(out["alpha_p"], direct["alpha_p"])
    with pytest.raises(ValueError, match="adaline"):
        factory.make("adaline")


def test_registry_builds_each_method_as_its_class(seed_for):
    # estimate/registry.hpp through accelid.make_estimator: the same numbers as the class with the same
    # options (bit for bit: the same C++ step), and the hooks say which columns the method has.
    rng = np.random.default_rng(seed_for(3101))
    z = free_motion(STABLE, 3000, alpha_p=12.0, amplitude=1500.0, phase=0.9, sigma=1.0, rng=rng)
    cases = {
        "kalman": (accelid.KalmanFilter, accelid.KalmanFilterOptions(sigma=1.0)),
        "lsq": (accelid.SlidingLsq, accelid.SlidingLsqOptions(window=629, sigma=1.0)),
        "adaptive": (accelid.AdaptiveEkf, accelid.AdaptiveEkfOptions(noise_std=1.0)),
    }
    for name, (cls, options) in cases.items():
        built = accelid.make_estimator(name, STABLE, options)
        assert built.name == name
        assert built.identifies_parameters == (name == "adaptive")
        assert built.can_smooth == (name == "adaptive")
        got, expected = built.run(z), cls(STABLE, options).run(z)
        for column in ("alpha_p", "alpha_c", "alpha_s", "alpha_p_std", "status"):
            np.testing.assert_array_equal(got[column], expected[column])
    assert accelid.make_estimator("lsq", STABLE, accelid.SlidingLsqOptions(window=629)).extra_output_names == (
        "alpha_c_abs", "alpha_s_abs", "t_ref")
    adaline = accelid.make_estimator("adaline", STABLE, accelid.AdalineOptions(window=629, sigma=1.0))
    assert adaline.learns_from_reference
    smoothed = accelid.make_estimator("adaptive", STABLE, accelid.AdaptiveEkfOptions(noise_std=1.0)).smooth(z)
    expected = accelid.AdaptiveSmoother(STABLE, accelid.AdaptiveEkfOptions(noise_std=1.0)).smooth(z)
    np.testing.assert_array_equal(smoothed["alpha_p"], expected["alpha_p"])
    with pytest.raises(ValueError, match="unknown method 'foo'"):
        accelid.make_estimator("foo", STABLE)
