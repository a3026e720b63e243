"""accelid.run_pipeline is `accelid estimate`'s pipeline: the same rows, warnings and summary lines.

Exact equality is the right tolerance for the same reason as in test_cli_equality.py: both sides run the same
compiled pipeline on bit-identical samples, so any difference is a difference in configuration.
"""

import subprocess

import numpy as np
import pytest

import accelid

WARNING = "accelid: warning: "
SUMMARY = "accelid: summary: "


def cli_run(cli, *args):
    done = subprocess.run([cli, "estimate", "--summary", *map(str, args)], capture_output=True, text=True)
    assert done.returncode == 0, done.stderr
    lines = done.stderr.splitlines()
    warnings = [line[len(WARNING):] for line in lines if line.startswith(WARNING)]
    summary = [line[len(SUMMARY):] for line in lines if line.startswith(SUMMARY)]
    return warnings, summary


def read_table(path):
    with open(path) as f:
        header = f.readline().strip().split(",")
        rows = [line.rstrip("\n").split(",") for line in f]
    out = {}
    for k, name in enumerate(header):
        if name == "status":
            out[name] = np.array([accelid.STATUS_NAMES.index(r[k]) for r in rows], dtype=np.uint8)
        else:
            out[name] = np.array([float(r[k]) if r[k] else np.nan for r in rows])
    return out


@pytest.fixture(scope="module")
def record(cli, tmp_path_factory):
    seed = 31
    print(f"seed = {seed}")
    path = tmp_path_factory.mktemp("pipeline") / "record.csv"
    subprocess.run([cli, "simulate", "--seed", str(seed), "--duration", "300", "--set", "sigma=0.7", "-o",
                    str(path)], check=True, capture_output=True)
    return path


def assert_same_run(cli, path, tmp_path, flags, **python):
    out = tmp_path / "cli.csv"
    warnings, summary = cli_run(cli, *flags, path, "-o", out)
    result = accelid.run_pipeline(path, **python)
    assert result["warnings"] == warnings
    assert result["summary"] == summary
    cli_rows = read_table(out)
    assert list(result["rows"]) == list(cli_rows)
    for name, column in cli_rows.items():
        np.testing.assert_array_equal(result["rows"][name], column, err_msg=name)
    return result


def test_kalman_sigma_warning_equals_the_cli(cli, record, tmp_path):
    result = assert_same_run(cli, record, tmp_path,
                             ["--method", "kalman", "--omega0", 0.1, "--xi", 0.005, "--sigma", 10, "--q-r", 1e-3],
                             method="kalman", omega0=0.1, xi=0.005,
                             options=accelid.KalmanFilterOptions(sigma=10.0, q_r=1e-3))
    assert result["warning_keys"] == ["sigma"]
    assert result["summary"][-1].startswith("  --sigma 10 arcsec is far from the noise std")


def test_lsq_short_window_warning_equals_the_cli(cli, record, tmp_path):
    result = assert_same_run(cli, record, tmp_path,
                             ["--method", "lsq", "--omega0", 0.1, "--xi", 0.005, "--window", 30],
                             method="lsq", omega0=0.1, xi=0.005,
                             options=accelid.SlidingLsqOptions(window=30, sigma=1.0))
    assert "short-window" in result["warning_keys"]


def test_adaptive_first_guess_from_the_data_equals_the_cli(cli, record, tmp_path):
    result = assert_same_run(cli, record, tmp_path, ["--method", "adaptive"], method="adaptive")
    assert any(line.startswith("start-up: first guess from the data") for line in result["summary"])
    far = assert_same_run(cli, record, tmp_path, ["--method", "adaptive", "--omega0", 0.2], method="adaptive",
                          omega0=0.2)
    assert "first-guess" in far["warning_keys"]


def test_window_fit_without_first_guesses_equals_the_cli(cli, record, tmp_path):
    result = assert_same_run(cli, record, tmp_path, ["--method", "window-fit"], method="window-fit")
    assert any(line.startswith("start-up: first guess from the data") for line in result["summary"])


def test_arrays_run_as_the_file(record):
    table = accelid.read_csv(record, ["t", "alpha"])
    options = accelid.KalmanFilterOptions(sigma=10.0)
    from_file = accelid.run_pipeline(record, "kalman", omega0=0.1, xi=0.005, options=options)
    from_times = accelid.run_pipeline(table["alpha"], "kalman", t=table["t"], omega0=0.1, xi=0.005, options=options)
    dt = table["t"][1] - table["t"][0]
    from_dt = accelid.run_pipeline(table["alpha"], "kalman", dt=dt, omega0=0.1, xi=0.005, options=options)
    for result in (from_times, from_dt):
        assert result["warnings"] == from_file["warnings"]
        # The same lines but the CSV's layout note ("input: fields separated by comma"): arrays are no text.
        assert result["summary"] == [line for line in from_file["summary"] if not line.startswith("input: ")]
        for name in ("alpha_p", "alpha_p_std", "status"):
            np.testing.assert_array_equal(result["rows"][name], from_file["rows"][name], err_msg=name)
    np.testing.assert_array_equal(from_times["rows"]["t"], table["t"])


def test_bad_input_raises():
    with pytest.raises(ValueError, match="dt"):
        accelid.run_pipeline(np.zeros(10), "kalman", omega0=0.1, xi=0.005)
    with pytest.raises(ValueError, match="omega0"):
        accelid.run_pipeline(np.zeros(10), "kalman", dt=1.0)
