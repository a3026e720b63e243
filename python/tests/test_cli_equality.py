"""The Python results equal the command line's for the same input.

Why exact equality is the right tolerance: the CSV writer prints every number in the shortest form that reads
back to the same double (std::to_chars), and both readers used here (the library's fast_float and Python's
float()) round correctly, so a CSV round trip is lossless. Both sides then call the same compiled library
functions on bit-identical samples in the same order, so the outputs must be bit-identical; any difference
is a difference in configuration, which is what this test is for.
"""

import csv
import os
import subprocess

import numpy as np
import pytest

import accelid

ESTIMATE_COLUMNS = ("alpha_p", "alpha_c", "alpha_s", "alpha_p_std", "nis")


def run(cli, *args):
    subprocess.run([cli, *map(str, args)], check=True, capture_output=True, text=True)


def read_estimates(path):
    """The CLI's estimate CSV: numeric columns as float64 (empty = NaN), status as accelid.Status codes."""
    with open(path, newline="") as f:
        rows = list(csv.DictReader(f))
    out = {}
    for name in rows[0]:
        if name == "status":
            out[name] = np.array([accelid.STATUS_NAMES.index(r[name]) for r in rows], dtype=np.uint8)
        else:
            out[name] = np.array([float(r[name]) if r[name] else np.nan for r in rows])
    return out


def assert_same(cli_out, py_out, columns):
    for name in columns:
        np.testing.assert_array_equal(cli_out[name], py_out[name], err_msg=name)


@pytest.fixture(scope="module")
def record(cli, tmp_path_factory):
    """A 200 s default record written by `accelid simulate`, and the same one from accelid.simulate."""
    seed = 20241
    print(f"seed = {seed}")
    path = tmp_path_factory.mktemp("cli") / "record.csv"
    run(cli, "simulate", "--seed", seed, "--duration", 200, "--set", "sigma=0.7", "-o", path)
    scenario = accelid.Scenario.default()
    scenario.duration = 200.0
    scenario.sigma = 0.7
    return path, accelid.simulate(scenario, seed)


def test_simulate_equals_the_cli(record):
    path, python_record = record
    from_cli = accelid.read_csv(path)
    assert list(from_cli) == list(python_record)
    assert_same(from_cli, python_record, python_record)


def test_kalman_and_lsq_equal_the_cli(cli, record, tmp_path):
    path, r = record
    dt = r["t"][1] - r["t"][0]  # the CLI's dt: the first time step of the file
    params = accelid.OscillatorParameters(omega0=0.1, xi=0.005, dt=dt)

    run(cli, "estimate", "--method", "kalman", "--omega0", 0.1, "--xi", 0.005, "--sigma", 0.7, "--q-r", 1e-4,
        path, "-o", tmp_path / "kalman.csv")
    kalman = accelid.KalmanFilter(params, sigma=0.7, q_r=1e-4).run(r["alpha"])
    assert_same(read_estimates(tmp_path / "kalman.csv"), kalman, ESTIMATE_COLUMNS + ("status",))

    run(cli, "estimate", "--method", "lsq", "--omega0", 0.1, "--xi", 0.005, "--window", 700, path,
        "-o", tmp_path / "lsq.csv")
    lsq = accelid.SlidingLsq(params, window=700, sigma=1.0).run(r["alpha"])  # the CLI's default sigma: 1"
    cli_lsq = read_estimates(tmp_path / "lsq.csv")
    assert_same(cli_lsq, lsq, ESTIMATE_COLUMNS + ("status",))
    c_abs, s_abs = accelid.amplitudes_at_absolute_origin(accelid.oscillation_basis(params), r["t"], lsq["alpha_c"],
                                                         lsq["alpha_s"])
    np.testing.assert_array_equal(cli_lsq["alpha_c_abs"], c_abs)
    np.testing.assert_array_equal(cli_lsq["alpha_s_abs"], s_abs)


def test_adaptive_filter_and_smoother_equal_the_cli(cli, record, tmp_path):
    path, r = record
    guess = accelid.OscillatorParameters(omega0=0.098, xi=0.005, dt=r["t"][1] - r["t"][0])
    adaptive_columns = ESTIMATE_COLUMNS + ("omega0", "omega0_std", "xi", "xi_std", "status")
    run(cli, "estimate", "--method", "adaptive", "--omega0", 0.098, "--xi", 0.005, path, "-o", tmp_path / "a.csv")
    assert_same(read_estimates(tmp_path / "a.csv"), accelid.AdaptiveEkf(guess).run(r["alpha"]), adaptive_columns)
    run(cli, "estimate", "--method", "adaptive", "--smooth", "--alpha-p-walk", 0.1, "--omega0", 0.098, "--xi", 0.005,
        path, "-o", tmp_path / "s.csv")
    smoothed = accelid.AdaptiveSmoother(guess, alpha_p_walk=0.1).smooth(r["alpha"])
    assert_same(read_estimates(tmp_path / "s.csv"), smoothed, adaptive_columns)


def test_adaptive_memory_options_equal_the_cli(cli, record, tmp_path):
    # docs/tracking.md: every memory option of the CLI is a field of AdaptiveEkfOptions, with the same result.
    path, r = record
    guess = accelid.OscillatorParameters(omega0=0.098, xi=0.005, dt=r["t"][1] - r["t"][0])
    adaptive_columns = ESTIMATE_COLUMNS + ("omega0", "omega0_std", "xi", "xi_std", "status")
    cases = [
        (["--memory-periods", 1.5, "--change-threshold", 30], dict(memory_periods=1.5, change_threshold=30.0)),
        (["--memory-s", 40, "--change-memory", 0.2, "--amplitude-walk-sigma", 0.5],
         dict(memory_s=40.0, change_memory=0.2, amplitude_walk_sigma=0.5)),
        (["--memory", "whole"], dict(memory_whole=True)),
        (["--change-threshold", "inf"], dict(change_threshold=float("inf"))),
        (["--damping-walk-sigma", 1e-3, "--startup-check", 2.5, "--reacquire-periods", 3],
         dict(damping_walk_sigma=1e-3, startup_check=2.5, reacquire_periods=3.0)),
    ]
    for i, (flags, fields) in enumerate(cases):
        out = tmp_path / f"m{i}.csv"
        run(cli, "estimate", "--method", "adaptive", "--omega0", 0.098, "--xi", 0.005, "--sigma", 0.7, *flags, path,
            "-o", out)
        python = accelid.AdaptiveEkf(guess, noise_std=0.7, **fields).run(r["alpha"])
        assert_same(read_estimates(out), python, adaptive_columns)
    run(cli, "estimate", "--method", "adaptive", "--smooth", "--memory-periods", 1, "--omega0", 0.098, "--xi", 0.005,
        path, "-o", tmp_path / "ms.csv")
    smoothed = accelid.AdaptiveSmoother(guess, memory_periods=1.0).smooth(r["alpha"])
    assert_same(read_estimates(tmp_path / "ms.csv"), smoothed, adaptive_columns)


def test_bad_memory_options_exit_2_naming_the_flag(cli, record):
    path, _ = record
    base = [cli, "estimate", "--method", "adaptive", "--omega0", "0.1", "--xi", "0.005", str(path), "-o", os.devnull]
    for flags, named in [(["--memory-periods", "0"], "--memory-periods"), (["--memory-s", "-1"], "--memory-s"),
                         (["--memory-s", "5", "--memory-periods", "2"], "--memory-periods"),
                         (["--memory", "whole", "--memory-s", "5"], "--memory whole"),
                         (["--change-threshold", "0"], "--change-threshold"),
                         (["--change-memory", "1.5"], "--change-memory"), (["--memory", "half"], "--memory")]:
        done = subprocess.run(base + flags, capture_output=True, text=True)
        assert done.returncode == 2, (flags, done.stderr)
        assert named in done.stderr, (flags, done.stderr)


def test_adaline_training_and_estimate_equal_the_cli(cli, tmp_path):
    # `accelid train --scenario FILE` simulates records from seed 1000 on, holds out the last 20 % and trains the
    # LS start weights of the assumed parameters; the same steps through the bindings must give the same weights.
    toml = tmp_path / "short.toml"
    toml.write_text("dt = 1.0\nduration = 300.0\nassumed_omega0 = 0.098\n")
    weights_path = tmp_path / "w.json"
    run(cli, "train", "--scenario", toml, "--records", 3, "-o", weights_path)
    from_cli = accelid.load_weights(weights_path, dt=1.0)

    scenario = accelid.Scenario.from_toml(toml)
    nominal = scenario.assumed_parameters()
    window = accelid.lsq_window_from_periods(nominal, 2.0)
    windows = accelid.simulated_training_set(scenario, window, 1000, records=3, stride=10)
    training, validation = windows.split_tail(0.2)
    trainer = accelid.AdalineTrainer(sigma_dk=scenario.sigma)
    weights, result = trainer.train(accelid.initial_weights(nominal, window), training, validation)
    np.testing.assert_array_equal(weights, from_cli.weights)
    assert (result.epochs, result.updates, result.reason) == (from_cli.result.epochs, from_cli.result.updates,
                                                              from_cli.result.reason)

    record_path = tmp_path / "record.csv"
    run(cli, "simulate", "--scenario", toml, "--seed", 5, "-o", record_path)
    run(cli, "estimate", "--method", "adaline", "--weights", weights_path, record_path, "-o", tmp_path / "e.csv")
    alpha = accelid.read_csv(record_path, ["alpha"])["alpha"]
    adaline = accelid.Adaline(nominal=from_cli.nominal, window=from_cli.window, sigma=from_cli.training.sigma_dk,
                              weights=from_cli.weights)
    assert_same(read_estimates(tmp_path / "e.csv"), adaline.run(alpha), ESTIMATE_COLUMNS + ("status",))


def test_raw_headerless_file_equals_the_cli(cli, record, tmp_path):
    # A logger's raw file (two preamble lines, then one angle per line): the CLI's --skip-lines --no-header
    # and read_csv(skip_lines=, no_header=) read the same samples, and the estimates are the same.
    path, r = record
    raw = tmp_path / "raw.txt"
    raw.write_text("trigger_start_deg, sample_rate, duration_sec\n0, 10, 200\n" +
                   "".join(f"{'' if np.isnan(a) else repr(float(a))}\n" for a in r["alpha"]))
    dt = r["t"][1] - r["t"][0]
    alpha = accelid.read_csv(raw, ["alpha"], skip_lines=2, no_header=True)["alpha"]
    np.testing.assert_array_equal(alpha, r["alpha"])
    run(cli, "estimate", "--method", "adaptive", "--omega0", 0.098, "--xi", 0.005, "--skip-lines", 2, "--no-header",
        "--dt", dt, raw, "-o", tmp_path / "raw.csv")
    guess = accelid.OscillatorParameters(omega0=0.098, xi=0.005, dt=dt)
    adaptive_columns = ESTIMATE_COLUMNS + ("omega0", "omega0_std", "xi", "xi_std", "status")
    assert_same(read_estimates(tmp_path / "raw.csv"), accelid.AdaptiveEkf(guess).run(alpha), adaptive_columns)


def test_window_fit_equals_the_cli(cli, record, tmp_path):
    path, r = record
    dt = r["t"][1] - r["t"][0]
    guess = accelid.OscillatorParameters(omega0=0.098, xi=0.004, dt=dt)
    columns = ESTIMATE_COLUMNS + ("omega0", "omega0_std", "xi", "xi_std", "status")
    run(cli, "estimate", "--method", "window-fit", "--omega0", 0.098, "--xi", 0.004, path, "-o", tmp_path / "w.csv")
    cli_out = read_estimates(tmp_path / "w.csv")
    assert_same(cli_out, accelid.WindowFit(guess).run(r["alpha"]), columns)
    # The registry's estimator, with options: the same rows; t_ref is the window's centre.
    run(cli, "estimate", "--method", "window-fit", "--omega0", 0.098, "--xi", 0.004, "--window-periods", 1.5,
        "--huber-k", 2.0, "--hac-lag-periods", 0.5, "--iterations", 2, path, "-o", tmp_path / "w2.csv")
    options = accelid.WindowFitOptions(window=accelid.lsq_window_from_periods(guess, 1.5), huber_k=2.0,
                                       hac_lag_periods=0.5, iterations=2)
    estimator = accelid.make_estimator("window-fit", guess, options)
    assert estimator.identifies_parameters
    assert estimator.extra_output_names == ("t_ref",)
    cli_out = read_estimates(tmp_path / "w2.csv")
    assert_same(cli_out, estimator.run(r["alpha"]), columns)
    np.testing.assert_allclose(cli_out["t_ref"], r["t"] - 0.5 * (options.window - 1) * dt, rtol=0, atol=1e-9)
