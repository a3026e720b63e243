"""Lab files as loggers write them: read_csv detects the delimiter like the CLI, reads decimal commas, columns by
number; spectral_guess finds the swing the CLI's adaptive start-up uses without --omega0."""

import subprocess

import numpy as np
import pytest

import accelid

from test_cli_equality import ESTIMATE_COLUMNS, assert_same, read_estimates, record, run  # noqa: F401


def lines(r, fmt):
    return "".join(fmt(repr(float(t)), repr(float(a))) for t, a in zip(r["t"], r["alpha"]))


@pytest.mark.parametrize("name,head,fmt,kwargs", [
    ("tabs.txt", "Logger\r\n\"Time ( s )\"\t\"Angle ( arcsec )\"\r\n", lambda t, a: f"{t}\t{a}\r\n",
     dict(skip_lines=1)),
    ("semicolons.csv", "t;alpha\n", lambda t, a: f"{t.replace('.', ',')};{a.replace('.', ',')}\n", {}),
    ("spaces.txt", "", lambda t, a: f"  {t}   {a}   0.5\n", dict(no_header=True)),
])
def test_read_csv_reads_lab_layouts_as_the_cli(cli, record, tmp_path, name, head, fmt, kwargs):
    path, r = record
    assert not np.isnan(r["alpha"]).any()  # a gap is an empty cell, which runs of spaces cannot hold
    clean = {"t": r["t"], "alpha": r["alpha"]}
    f = tmp_path / name
    f.write_text(head + lines(clean, fmt), newline="")
    table = accelid.read_csv(f, ["1", "2"], **kwargs) if not kwargs.get("no_header") else accelid.read_csv(f, **kwargs)
    np.testing.assert_array_equal(table["1"] if "1" in table else table["t"], clean["t"])
    np.testing.assert_array_equal(table["2"], clean["alpha"])
    # The CLI reads the same samples: its Kalman filter's rows equal the library's on read_csv's alpha.
    flags = ["--skip-lines", kwargs["skip_lines"]] if "skip_lines" in kwargs else []
    flags += ["--no-header"] if kwargs.get("no_header") else []
    run(cli, "estimate", "--method", "kalman", "--omega0", 0.1, "--xi", 0.005, "--sigma", 1, *flags, "--time-col", 1,
        "--signal-col", 2, f, "-o", tmp_path / "k.csv")
    dt = clean["t"][1] - clean["t"][0]
    kalman = accelid.KalmanFilter(accelid.OscillatorParameters(omega0=0.1, xi=0.005, dt=dt), sigma=1.0)
    assert_same(read_estimates(tmp_path / "k.csv"), kalman.run(table["2"]), ESTIMATE_COLUMNS + ("status",))


def test_read_csv_delimiter_is_forced_or_refused(tmp_path):
    f = tmp_path / "t.csv"
    f.write_text("t alpha\n0 1\n0.1 2\n")
    assert list(accelid.read_csv(f, delimiter="spaces")["alpha"]) == [1.0, 2.0]
    with pytest.raises(ValueError, match="use auto, comma"):
        accelid.read_csv(f, delimiter="pipe")


def test_spectral_guess_finds_the_default_element(record):
    _, r = record
    dt = r["t"][1] - r["t"][0]
    g = accelid.spectral_guess(r["alpha"], dt, min_periods=3)  # 200 s: 3.2 periods
    assert g["ok"], g
    # The default element: w0 0.1 rad/s; the periodogram's rate within a padded bin (2 pi / (8192 dt)).
    assert abs(g["rate"] - np.sqrt(0.1**2 - 0.005**2)) < 2 * np.pi / (8192 * dt)
    noise = np.random.default_rng(3).normal(size=4096)
    assert accelid.spectral_guess(noise, dt)["status"] == accelid.Status.RANK_DEFICIENT
