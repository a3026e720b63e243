"""The acceleration model and the calibration from Python, and their equality with the command line.

Exact equality is the right tolerance for the CLI comparisons (see test_cli_equality.py): the same compiled
functions on bit-identical inputs; the CSV and JSON numbers are written in round-trip form.
"""

import json
import math
import subprocess

import numpy as np
import pytest

import accelid

G = 9.80665


def calibration_scenario():
    s = accelid.Scenario.default()
    for key, value in dict(omega0=1.0, xi=0.05, assumed_omega0=1.0, assumed_xi=0.05, amplitude_deg=0.05,
                           duration=479.9, accel_model="linear", accel_units="m/s2", accel_scale=100.0,
                           accel_bias=50.0, position_duration=60.0).items():
        setattr(s, key, value)
    s.accel_positions = [G * math.cos(k * math.pi / 4) for k in range(8)]
    return s


def test_model_round_trip_and_range():
    m = accelid.AccelerationModel("pendulum", bias=10.0)
    for a in np.linspace(-50.0, 50.0, 101):
        assert abs(m.acceleration(m.angle(a)) - a) <= 1e-12 * max(1.0, abs(a)) * (1 + (a / G) ** 2)
    with pytest.raises(ValueError, match="90 deg"):
        m.acceleration(10.0 + 324000.0)
    lin = accelid.AccelerationModel("linear", scale_factor=100.0, bias=50.0)
    out = lin.convert(np.array([150.0, np.nan]), np.array([1.0, np.nan]))
    assert out["accel"][0] == 1.0 and out["accel_std"][0] == 0.01
    assert np.isnan(out["accel"][1])
    with pytest.raises(ValueError, match="scale_factor"):
        accelid.AccelerationModel("linear", scale_factor=0.0)


def test_simulated_record_has_accel_true(seed_for):
    s = calibration_scenario()
    r = accelid.simulate(s, seed=seed_for(3))
    assert r["accel_true"][0] == G and r["accel_true"][-1] == pytest.approx(G * math.cos(7 * math.pi / 4))
    assert "accel_true" not in accelid.simulate(accelid.Scenario.default(), seed=1)
    assert s.accel_positions == pytest.approx([G * math.cos(k * math.pi / 4) for k in range(8)])


def test_calibrate_cli_equals_python(cli, tmp_path, seed_for):
    seed = seed_for(5)
    s = calibration_scenario()
    r = accelid.simulate(s, seed=seed)
    csv_path = tmp_path / "cal.csv"
    cols = ["t", "alpha", "accel_true"]
    with open(csv_path, "w") as f:
        f.write(",".join(cols) + "\n")
        for row in zip(*(r[c] for c in cols)):
            f.write(",".join(repr(float(v)) for v in row) + "\n")
    json_path = tmp_path / "cal.json"
    subprocess.run([cli, "calibrate", "--omega0", "1", "--xi", "0.05", "--known-col", "accel_true",
                    str(csv_path), "-o", str(json_path)], check=True, capture_output=True, text=True)
    py = accelid.calibrate(r["t"], r["alpha"], r["accel_true"], omega0=1.0, xi=0.05, source=str(csv_path),
                           first_line=2)
    assert py["status"] == "ok"
    assert py["json"] == json_path.read_text()
    model = accelid.load_calibration(json_path)
    assert model.scale_factor == py["model"].scale_factor and model.bias == py["model"].bias
    np.testing.assert_array_equal(model.covariance, py["model"].covariance)
    assert abs(model.scale_factor - 100.0) <= 3 * math.sqrt(model.covariance[1, 1])

    # estimate --accel: the accel columns are the model's convert() of the CLI's alpha_p, alpha_p_std.
    out = subprocess.run([cli, "estimate", "--method", "kalman", "--omega0", "1", "--xi", "0.05", "--accel",
                          str(json_path), str(csv_path)], check=True, capture_output=True, text=True).stdout
    lines = out.splitlines()
    header = lines[0].split(",")
    table = np.array([[float(c) if c else np.nan for c in l.split(",")[:-1]] for l in lines[1:]])
    col = {name: table[:, i] for i, name in enumerate(header[:-1])}
    kalman = accelid.KalmanFilter(accelid.OscillatorParameters(omega0=1.0, xi=0.05, dt=0.1)).run(r["alpha"])
    np.testing.assert_array_equal(col["alpha_p"], kalman["alpha_p"])
    conv = model.convert(kalman["alpha_p"], kalman["alpha_p_std"])
    np.testing.assert_array_equal(col["accel"], conv["accel"])
    np.testing.assert_array_equal(col["accel_std"], conv["accel_std"])

    with pytest.raises(accelid.CalibrationFileError, match="field 'units'"):
        accelid.load_calibration(json_path, units="mGal")
    bad = json.loads(json_path.read_text())
    bad["version"] = 2
    (tmp_path / "v2.json").write_text(json.dumps(bad))
    with pytest.raises(accelid.CalibrationFileError, match="field 'version'"):
        accelid.load_calibration(tmp_path / "v2.json")
    with pytest.raises(accelid.CalibrationError, match="at least 3 positions"):
        accelid.calibrate(r["t"][:1200], r["alpha"][:1200], r["accel_true"][:1200], omega0=1.0, xi=0.05)
