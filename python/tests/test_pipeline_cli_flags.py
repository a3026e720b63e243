"""accelid.run_pipeline with the CLI's --units/--signal-scale, --follow, --accel and --stamp: the same rows,
warnings and summary lines as `accelid estimate` with those flags.

Exact equality, as in test_pipeline.py: both sides run the same compiled pipeline on the same samples.
"""

import subprocess

import numpy as np
import pytest

import accelid
from test_pipeline import assert_same_run

RAD_PER_ARCSEC = np.pi / (180.0 * 3600.0)
KALMAN = ["--method", "kalman", "--omega0", 0.1, "--xi", 0.005]


@pytest.fixture(scope="module")
def record(cli, tmp_path_factory):
    seed = 37
    print(f"seed = {seed}")
    path = tmp_path_factory.mktemp("pipeline_flags") / "record.csv"
    subprocess.run([cli, "simulate", "--seed", str(seed), "--duration", "300", "-o", str(path)], check=True,
                   capture_output=True)
    return path


def test_signal_scale_equals_the_cli(cli, record, tmp_path):
    # The record in arcsec read as "mV" of 1 arcsec each: the estimator sees the same radians.
    result = assert_same_run(cli, record, tmp_path,
                             KALMAN + ["--units", "mV", "--signal-scale", repr(RAD_PER_ARCSEC), "--sigma", 1],
                             method="kalman", omega0=0.1, xi=0.005, units="mV", signal_scale=RAD_PER_ARCSEC,
                             options=accelid.KalmanFilterOptions(sigma=1.0))
    assert any("rad per mV" in line for line in result["summary"])


def test_linear_units_equal_the_cli(cli, record, tmp_path):
    result = assert_same_run(cli, record, tmp_path, ["--method", "adaptive", "--units", "linear"],
                             method="adaptive", units="linear")
    assert any(line.startswith("units: linear") for line in result["summary"])


def test_non_angle_units_are_refused_as_the_cli_refuses_them(record):
    with pytest.raises(ValueError, match="signal_scale RAD_PER_UNIT"):
        accelid.run_pipeline(record, "adaptive", units="mV")
    with pytest.raises(ValueError, match="give options' sigma"):
        accelid.run_pipeline(record, "kalman", omega0=0.1, xi=0.005, units="mV", signal_scale=1e-6)


def test_follow_with_a_first_guess_equals_the_cli(cli, record, tmp_path):
    # --follow with --omega0 does not hold the first rows back for the data's first guess.
    proc = subprocess.run([cli, "estimate", "--summary", "--follow", "--method", "adaptive", "--omega0", "0.1",
                           "-"], stdin=open(record), capture_output=True, text=True)
    assert proc.returncode == 0, proc.stderr
    cli_summary = [line[len("accelid: summary: "):] for line in proc.stderr.splitlines()
                   if line.startswith("accelid: summary: ")]
    result = accelid.run_pipeline(record, "adaptive", omega0=0.1, follow=True)
    assert result["summary"] == cli_summary
    header = proc.stdout.splitlines()[0].split(",")
    assert list(result["rows"]) == header


def test_stamp_centroid_equals_the_cli(cli, record, tmp_path):
    assert_same_run(cli, record, tmp_path,
                    ["--method", "lsq", "--omega0", 0.1, "--xi", 0.005, "--window", 200, "--stamp", "centroid"],
                    method="lsq", omega0=0.1, xi=0.005, stamp="centroid",
                    options=accelid.SlidingLsqOptions(window=200, sigma=1.0))


def test_accel_columns_equal_the_cli(cli, record, tmp_path):
    model = accelid.AccelerationModel(scale_factor=2.0e4, bias=3.0, units="m/s2", signal_units="arcsec")
    result = assert_same_run(cli, record, tmp_path, KALMAN + ["--accel-scale", 2.0e4, "--accel-bias", 3.0],
                             method="kalman", omega0=0.1, xi=0.005, accel=model)
    assert "accel" in result["rows"] and "accel_std" in result["rows"]
