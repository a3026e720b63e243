"""accelid.plot draws the evaluation's figures from Python data (Agg backend, files checked)."""

import numpy as np
import pytest

import accelid
import accelid.plot

PNG = b"\x89PNG\r\n\x1a\n"


@pytest.fixture(scope="module")
def evaluation():
    s = accelid.Scenario.default()
    s.dt, s.duration = 1.0, 300.0
    return accelid.evaluate(s, ["kalman", "lsq"], runs=3, base_seed=9)


def test_evaluation_figures_are_written_with_labelled_axes(evaluation, tmp_path):
    figures = accelid.plot.evaluation_figures(evaluation, prefix=str(tmp_path / "eval_"))
    assert set(figures) == {"signal", "error", "rmse"}
    for name in figures:
        data = (tmp_path / f"eval_{name}.png").read_bytes()
        assert data.startswith(PNG) and len(data) > 10000, name
    top, bottom = figures["signal"].axes
    assert top.get_ylabel() == "angle (arcsec)" and bottom.get_ylabel() == "alpha_P (arcsec)"
    assert [line.get_label() for line in bottom.get_lines()] == ["kalman", "lsq", "truth"]
    (rmse,) = figures["rmse"].axes
    assert rmse.get_yscale() == "log" and rmse.get_xlabel() == "time (s)"
    # The error figure shows the +-CRLB band: its y range covers at least 4 CRLB either side.
    (err,) = figures["error"].axes
    lo, hi = err.get_ylim()
    assert hi >= 4 * evaluation["crlb"].known * (1 - 1e-12) and lo == -hi


def test_figures_from_plain_arrays_and_run_dicts(tmp_path):
    s = accelid.Scenario.default()
    s.duration = 200.0
    r = accelid.simulate(s, 2)
    lsq = accelid.SlidingLsq(s.assumed_parameters(), window=1257, sigma=s.sigma).run(r["alpha"])
    kalman = accelid.KalmanFilter(s.assumed_parameters(), sigma=s.sigma).run(r["alpha"])
    path = tmp_path / "signal.png"
    fig = accelid.plot.signal(r["t"], r["alpha"], r["alpha_p_true"], {"lsq": lsq, "kalman": kalman["alpha_p"]},
                              path=path)
    assert path.read_bytes().startswith(PNG) and len(fig.axes) == 2
    fig = accelid.plot.error(r["t"], r["alpha_p_true"], {"lsq": lsq}, crlb=accelid.cramer_rao_bounds(s),
                             path=tmp_path / "error.svg")
    assert (tmp_path / "error.svg").read_text().lstrip().startswith("<?xml")
    with pytest.raises(ValueError, match="estimates\\['short'\\]"):
        accelid.plot.error(r["t"], r["alpha_p_true"], {"short": np.zeros(3)})


def test_sweep_figure(tmp_path):
    s = accelid.Scenario.default()
    s.dt, s.duration = 1.0, 300.0
    sweep = accelid.sweep(s, "window_periods=1:3:3", ["lsq"], runs=2)
    fig = accelid.plot.sweep(sweep, path=tmp_path / "sweep.png")
    (ax,) = fig.axes
    assert ax.get_xlabel() == sweep["axis_label"] and ax.get_yscale() == "log"
    assert (tmp_path / "sweep.png").read_bytes().startswith(PNG)
