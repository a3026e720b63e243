"""Weights files and CSV reading through the bindings (mirrors tests/weights_json_test.cpp, tests/csv_test.cpp):
exact round trips and errors that name the file, the line and the field."""

import json

import numpy as np
import pytest

import accelid


def weights_file(window=20):
    nominal = accelid.OscillatorParameters(omega0=0.1, xi=0.005, dt=1.0)
    rng = np.random.default_rng(5)
    return accelid.WeightsFile(nominal=nominal, init="zero", weights=rng.standard_normal((3, window)) / 3.0,
                               training_windows=12, validation_windows=3)


def test_weights_round_trip_is_exact(tmp_path):
    f = weights_file()
    path = tmp_path / "w.json"
    accelid.save_weights(path, f)
    back = accelid.load_weights(path, window=20, dt=1.0)
    np.testing.assert_array_equal(back.weights, f.weights)
    assert back.window == 20 and back.init == "zero" and back.nominal.dt == 1.0
    assert (back.training_windows, back.validation_windows) == (12, 3)
    assert back.training == f.training
    assert accelid.parse_weights(f.to_json()).weights.tolist() == f.weights.tolist()


def test_weights_errors_name_the_file_and_the_field(tmp_path):
    path = tmp_path / "w.json"
    accelid.save_weights(path, weights_file())
    with pytest.raises(accelid.WeightsFileError, match="window"):
        accelid.load_weights(path, window=21)
    document = json.loads(path.read_text())
    document["version"] = 2
    path.write_text(json.dumps(document))
    with pytest.raises(accelid.WeightsFileError, match=r"w\.json: field 'version'") as caught:
        accelid.load_weights(path)
    assert isinstance(caught.value, accelid.Error) and isinstance(caught.value, RuntimeError)
    path.write_text('{"format": ')
    with pytest.raises(accelid.WeightsFileError, match="w.json"):
        accelid.load_weights(path)
    with pytest.raises(accelid.WeightsFileError, match="finite"):
        accelid.save_weights(tmp_path / "x.json", accelid.WeightsFile(weights=np.full((3, 4), np.nan)))


def test_read_csv_keeps_gaps_and_names_the_bad_line(tmp_path):
    path = tmp_path / "r.csv"
    path.write_text("# a comment\nt,alpha,status\n0,1.5,ok\n0.1,,gap\n0.2,1e-3,ok\n")
    columns = accelid.read_csv(path, ["t", "alpha"])
    np.testing.assert_array_equal(columns["t"], [0.0, 0.1, 0.2])
    assert columns["alpha"][0] == 1.5 and np.isnan(columns["alpha"][1]) and columns["alpha"][2] == 1e-3
    with pytest.raises(accelid.CsvError, match=r"r\.csv:3"):
        accelid.read_csv(path)  # the status column is text
    with pytest.raises(accelid.CsvError, match="nope"):
        accelid.read_csv(path, ["nope"])


def test_read_csv_skips_a_preamble_and_reads_headerless_columns(tmp_path):
    path = tmp_path / "raw.txt"
    path.write_text("trigger_start_deg, sample_rate, duration_sec\n90, 1000, 5 \n0,-90.36\n0.001,-90.64\n0.002,x\n")
    with pytest.raises(accelid.CsvError, match=r"raw\.txt:5"):
        accelid.read_csv(path, skip_lines=2, no_header=True)
    path.write_text("trigger_start_deg, sample_rate, duration_sec\n90, 1000, 5 \n0,-90.36\n0.001,-90.64\n")
    columns = accelid.read_csv(path, skip_lines=2, no_header=True)
    assert list(columns) == ["1", "2"]
    np.testing.assert_array_equal(columns["2"], [-90.36, -90.64])
    named = accelid.read_csv(path, ["t", "angle"], skip_lines=2, no_header=True)
    np.testing.assert_array_equal(named["t"], [0.0, 0.001])
    with pytest.raises(accelid.CsvError, match="column names"):
        accelid.read_csv(path, ["angle"], skip_lines=2, no_header=True)
