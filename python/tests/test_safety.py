"""Bad input through the bindings is refused with a clear exception naming the path or the value (the CLI's
cases: tests/cli_safety_test.cpp; docs/errors.md)."""

import json
import subprocess

import numpy as np
import pytest

import accelid


def test_read_csv_of_a_directory_names_it(tmp_path):
    with pytest.raises(IsADirectoryError, match=str(tmp_path)):
        accelid.read_csv(tmp_path)
    with pytest.raises(OSError, match="missing.csv"):
        accelid.read_csv(tmp_path / "missing.csv")


def test_scenario_from_a_directory_names_it(tmp_path):
    with pytest.raises(accelid.ScenarioFileError, match="is a directory"):
        accelid.Scenario.from_toml(tmp_path)
    with pytest.raises(accelid.Error, match="neither a built-in"):
        accelid.Scenario.load(str(tmp_path / "missing.toml"))


def test_complex_samples_are_refused():
    p = accelid.OscillatorParameters(omega0=0.1, xi=0.005, dt=0.1)
    kalman = accelid.KalmanFilter(p)
    with pytest.raises(TypeError, match="complex"):
        kalman.run(np.ones(10, dtype=complex))
    with pytest.raises(TypeError, match="complex"):
        kalman.run([1.0, 2.0 + 1.0j])
    assert len(kalman.run(np.ones(10))["alpha_p"]) == 10  # real input still accepted


def test_adaline_default_window_is_the_clis(cli, tmp_path):
    nominal = accelid.OscillatorParameters(omega0=0.1, xi=0.005, dt=0.1)
    expected = accelid.lsq_window_from_periods(nominal, 2.0)
    assert accelid.Adaline(nominal=nominal).window == expected
    # `accelid train` with the same nominal parameters and its default window writes the same K.
    record = tmp_path / "c.csv"
    weights = tmp_path / "w.json"
    subprocess.run([cli, "simulate", "--duration", "300", "-o", str(record)], check=True)
    subprocess.run([cli, "train", "--calibration", str(record), "--omega0", "0.1", "--xi", "0.005", "--max-epochs",
                    "1", "-o", str(weights)], check=True, capture_output=True)
    assert json.loads(weights.read_text())["window"] == expected
