"""accelid.plot: the figures of the evaluation (what `accelid evaluate --output` draws with gnuplot), drawn by
matplotlib from Python data.

    signal(t, alpha, alpha_p_true, estimates)     measured angle and true alpha_P (top); each method's alpha_P
                                                  estimate and the truth (bottom)
    error(t, alpha_p_true, estimates, crlb=...)   alpha_P error of each method against time, over the +-CRLB band
    rmse(evaluation)                              ensemble RMSE of alpha_P against time (log scale) with both CRLBs
    sweep(sweep_result)                           alpha_P RMSE against the swept value, one line per method
    evaluation_figures(evaluation)                signal, error and rmse of one accelid.evaluate() result

`estimates` maps a method name to an alpha_P array or to an estimator's run() dict. `crlb` is a number or an
accelid.CramerRaoBounds. Every function returns a matplotlib Figure (and writes it when `path` is given), draws
on a non-interactive figure (no pyplot state, so it works under any backend, Agg included) and labels the
axes with their units.
"""

import math

import numpy as np
from matplotlib.figure import Figure

# The colours of src/evaluate/figures.cpp, so both sets of figures read the same (plus one for the smoother).
METHOD_COLOURS = {"kalman": "#1f77b4", "lsq": "#d62728", "adaline": "#2ca02c", "adaptive": "#ff7f0e",
                  "smoother": "#9467bd"}
_OTHER_COLOURS = ("#8c564b", "#e377c2", "#17becf", "#bcbd22", "#7f7f7f")


def _colour(name, k):
    return METHOD_COLOURS.get(name, _OTHER_COLOURS[k % len(_OTHER_COLOURS)])


def _alpha_p(estimate):
    if isinstance(estimate, dict):
        return np.asarray(estimate["alpha_p"], dtype=float)
    return np.asarray(estimate, dtype=float)


def _known(crlb):
    if crlb is None:
        return math.nan
    return float(getattr(crlb, "known", crlb))


def _finish(fig, path, dpi):
    if path is not None:
        fig.savefig(path, dpi=dpi)
    return fig


def _every(t, alpha_p_true, estimates):
    n = len(t)
    if len(alpha_p_true) != n:
        raise ValueError(f"alpha_p_true: {len(alpha_p_true)} samples, t has {n}")
    out = {}
    for name, e in estimates.items():
        a = _alpha_p(e)
        if a.shape != (n,):
            raise ValueError(f"estimates['{name}']: shape {a.shape}, expected ({n},) like t")
        out[name] = a
    return out


def signal(t, alpha, alpha_p_true, estimates, units="arcsec", title="signal and alpha_P estimates", path=None,
           size=(10, 8.4), dpi=100):
    """Top: the measured angle and the true alpha_P. Bottom: each method's alpha_P and the truth."""
    t = np.asarray(t, dtype=float)
    truth = np.asarray(alpha_p_true, dtype=float)
    estimates = _every(t, truth, estimates)
    fig = Figure(figsize=size)
    top, bottom = fig.subplots(2, 1, sharex=True)
    top.plot(t, alpha, lw=0.8, color="#a0a0a0", label="measured alpha*")
    top.plot(t, truth, lw=2, color="#000000", label="true alpha_P")
    top.set_ylabel(f"angle ({units})")
    top.legend(loc="upper right")
    values = [truth[np.isfinite(truth)]]
    for k, (name, a) in enumerate(estimates.items()):
        bottom.plot(t, a, lw=1.2, color=_colour(name, k), label=name)
        values.append(a[np.isfinite(a)])
    bottom.plot(t, truth, lw=2, ls="--", color="#000000", label="truth")
    finite = np.concatenate(values)
    if finite.size:
        # The estimate range of figures.cpp: start-up transients of the order of the amplitude must not
        # flatten the steady state, so the axis spans the truth and the estimates' central 98 %.
        lo, hi = np.percentile(finite, [1, 99])
        lo, hi = min(lo, truth.min()), max(hi, truth.max())
        pad = max(0.25 * (hi - lo), 1e-9 * max(abs(lo), 1.0))
        bottom.set_ylim(lo - pad, hi + pad)
    bottom.set_xlabel("time (s)")
    bottom.set_ylabel(f"alpha_P ({units})")
    bottom.legend(loc="upper right", ncol=2)
    fig.suptitle(title)
    fig.tight_layout()
    return _finish(fig, path, dpi)


def error(t, alpha_p_true, estimates, crlb=None, units="arcsec", title="alpha_P error", path=None, size=(10, 6),
          dpi=100):
    """alpha_P estimate - truth of each method against time, over the +-CRLB band (w0, xi known)."""
    t = np.asarray(t, dtype=float)
    truth = np.asarray(alpha_p_true, dtype=float)
    estimates = _every(t, truth, estimates)
    bound = _known(crlb)
    fig = Figure(figsize=size)
    ax = fig.subplots()
    limit = 4.0 * bound if math.isfinite(bound) else 0.0
    if math.isfinite(bound):
        ax.fill_between(t, -bound, bound, color="#c8d8f0", alpha=0.7, lw=0,
                        label=f"+-CRLB (w0, xi known) = {bound:.3g} {units}")
    for k, (name, a) in enumerate(estimates.items()):
        e = a - truth
        ax.plot(t, e, lw=1.0, color=_colour(name, k), label=name)
        finite = e[np.isfinite(e)]
        if finite.size:
            limit = max(limit, 3.0 * float(np.sqrt(np.mean(finite ** 2))))
    if limit > 0.0:
        ax.set_ylim(-limit, limit)
    ax.set_xlabel("time (s)")
    ax.set_ylabel(f"alpha_P error ({units})")
    ax.set_title(title)
    ax.legend(loc="upper right")
    fig.tight_layout()
    return _finish(fig, path, dpi)


def _bound_lines(ax, crlb, units):
    known = _known(crlb)
    unknown = float(getattr(crlb, "unknown", math.nan)) if crlb is not None else math.nan
    if math.isfinite(known) and known > 0:
        ax.axhline(known, ls="--", lw=1.5, color="#000000", label=f"CRLB, w0 and xi known ({known:.3g} {units})")
    if math.isfinite(unknown) and unknown > 0:
        ax.axhline(unknown, ls=":", lw=1.5, color="#606060", label=f"CRLB, w0 and xi unknown ({unknown:.3g} {units})")


def rmse(evaluation, title=None, path=None, size=(10, 6), dpi=100):
    """The ensemble RMSE of alpha_P over all runs against time (log scale), with both CRLBs."""
    units = evaluation.get("units", "arcsec")
    t = np.asarray(evaluation["t"], dtype=float)
    if t.size == 0:
        raise ValueError("evaluation: no curves (evaluate with keep_curves=True)")
    fig = Figure(figsize=size)
    ax = fig.subplots()
    for k, (name, m) in enumerate(evaluation["methods"].items()):
        curve = np.asarray(m["ensemble_rmse"], dtype=float)
        ax.plot(t, np.where(curve > 0, curve, np.nan), lw=1.5, color=_colour(name, k), label=name)
    _bound_lines(ax, evaluation.get("crlb"), units)
    ax.set_yscale("log")
    ax.set_xlabel("time (s)")
    ax.set_ylabel(f"alpha_P RMSE over {evaluation.get('runs', '?')} runs ({units})")
    ax.set_title(title or f"alpha_P RMSE, scenario {evaluation['scenario'].name}")
    ax.legend(loc="upper right")
    fig.tight_layout()
    return _finish(fig, path, dpi)


def sweep(sweep_result, title=None, path=None, size=(10, 6), dpi=100):
    """alpha_P RMSE against the swept value (log scale), one line per method, with the known-parameter CRLB."""
    units = sweep_result.get("units", "arcsec")
    axis = np.asarray(sweep_result["axis"], dtype=float)
    fig = Figure(figsize=size)
    ax = fig.subplots()
    ax.plot(axis, sweep_result["crlb_known"], ls="--", lw=1.5, color="#000000", label="CRLB, w0 and xi known")
    for k, (name, m) in enumerate(sweep_result["methods"].items()):
        ax.plot(axis, m["rmse"], marker="o", ms=4, lw=1.5, color=_colour(name, k), label=name)
    ax.set_yscale("log")
    ax.set_xlabel(sweep_result.get("axis_label", sweep_result["key"]))
    ax.set_ylabel(f"alpha_P RMSE ({units})")
    ax.set_title(title or f"alpha_P RMSE against {sweep_result['key']}")
    ax.legend(loc="center left", bbox_to_anchor=(1.0, 0.5))
    fig.tight_layout()
    return _finish(fig, path, dpi)


def evaluation_figures(evaluation, prefix=None, dpi=100):
    """{'signal', 'error', 'rmse'} figures of one accelid.evaluate() result (run 0 and the ensemble), written to
    <prefix>signal.png, ... when `prefix` is given."""
    units = evaluation.get("units", "arcsec")
    estimates = {name: m["run0_alpha_p"] for name, m in evaluation["methods"].items()}
    name = evaluation["scenario"].name
    figures = {
        "signal": signal(evaluation["t"], evaluation["alpha"], evaluation["alpha_p_true"], estimates, units=units,
                         title=f"run 0 of scenario {name}"),
        "error": error(evaluation["t"], evaluation["alpha_p_true"], estimates, crlb=evaluation["crlb"], units=units,
                       title=f"alpha_P error, run 0 of scenario {name}"),
        "rmse": rmse(evaluation),
    }
    if prefix is not None:
        for key, fig in figures.items():
            fig.savefig(f"{prefix}{key}.png", dpi=dpi)
    return figures
