#!/usr/bin/env python3
"""The hard scenario (docs/theory.md 5.4) through every estimator, notebook style: simulate, estimate, compare with
the truth and the Cramer-Rao bound, save a figure.

    PYTHONPATH=build/release/python /usr/bin/python3 examples/hard_scenario.py --output hard.png

The scenario is non-stationary: the element's w0 drifts by 3 % over the record and the estimators are told a
w0 2 % low, alpha_P changes by 10" around t = 300 s, and there are a thermal drift, a harmonic disturbance,
coloured noise, outliers and quantisation. The paper's estimators (Kalman filter, sliding least squares) are
biased by the wrong w0; the ADALINE trained on simulated records of the scenario and the self-calibrating
estimator (which identifies w0 and xi itself) are not.
"""

import argparse
import math
import pathlib

import numpy as np

import accelid
import accelid.plot

# %% Arguments (a notebook would just set these two).
parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
parser.add_argument("--output", default="hard_scenario.png", help="figure file (PNG, SVG, PDF by extension)")
parser.add_argument("--seed", type=int, default=1, help="seed of the simulated record")
args = parser.parse_args()

# %% Simulate: a dict of numpy arrays, t, alpha (the measured angle) and the truth columns.
scenario = accelid.Scenario.hard()
record = accelid.simulate(scenario, seed=args.seed)
t, alpha, truth = record["t"], record["alpha"], record["alpha_p_true"]
print(f"scenario {scenario.name}, seed {args.seed}: {len(t)} samples at dt = {scenario.dt} s, units {scenario.units}")

# %% What the estimators are told: the assumed w0 and xi (not the true ones) and the white-noise sigma.
params = scenario.assumed_parameters()
sigma = scenario.sigma
window = accelid.lsq_window_from_periods(params, 2.0)  # the LSQ / ADALINE window: 2 damped periods
amplitude = scenario.amplitude_deg * 3600.0           # the Kalman prior (17): the release amplitude, arcsec

# %% The ADALINE learns from simulated records of the same scenario (seeds far from the evaluated one).
windows = accelid.simulated_training_set(scenario, window, first_seed=2 ** 62, records=4, stride=10)
training, validation = windows.split_tail(0.25)
trainer = accelid.AdalineTrainer(gamma=0.5, max_epochs=20, sigma_dk=sigma)
weights, result = trainer.train(accelid.initial_weights(params, window), training, validation)
print(f"ADALINE: {result.epochs} epochs on {len(training)} windows, stopped: {result.reason}")

# %% Every estimator over the whole record (run: one call, numpy columns filled in C++).
estimators = {
    "kalman": accelid.KalmanFilter(params, sigma=sigma, a_max=amplitude),
    "lsq": accelid.SlidingLsq(params, window=window, sigma=sigma),
    "adaline": accelid.Adaline(nominal=params, window=window, sigma=sigma, weights=weights),
    # The random walks this scenario needs (adaptive_ekf.hpp; tests/adaptive_scenarios_test.cpp).
    "adaptive": accelid.AdaptiveEkf(params, noise_std=sigma, alpha_p_walk=0.4, omega0_walk=5e-4, xi_walk=1e-3,
                                    amplitude_walk=5.0),
}
estimates = {name: estimator.run(alpha) for name, estimator in estimators.items()}
estimates["smoother"] = accelid.AdaptiveSmoother(params, estimators["adaptive"].options).smooth(alpha)

# %% Compare with the truth over the second half (after the alpha_P change) and with the CRLB.
crlb = accelid.cramer_rao_bounds(scenario)
second_half = t >= t[-1] / 2
print(f"CRLB of a {crlb.window}-sample window: {crlb.known:.3g}\" (w0, xi known), {crlb.unknown:.3g}\" (unknown)")
print(f"{'method':10} {'RMSE (2nd half)':>16} {'bias':>9} {'RMSE / CRLB':>12}")
lines = []
for name, out in estimates.items():
    e = (out["alpha_p"] - truth)[second_half]
    e = e[np.isfinite(e)]
    rmse = math.sqrt(np.mean(e ** 2))
    lines.append(f"{name:10} {rmse:15.3g}\" {np.mean(e):8.3g}\" {rmse / crlb.known:12.3g}")
    print(lines[-1])

# %% The figure: the signal and every estimate against the truth, and the error against the CRLB.
output = pathlib.Path(args.output)
output.parent.mkdir(parents=True, exist_ok=True)
accelid.plot.signal(t, alpha, truth, estimates, title=f"hard scenario, seed {args.seed}", path=output)
error_path = output.with_name(output.stem + "_error" + output.suffix)
accelid.plot.error(t, truth, estimates, crlb=crlb, title="alpha_P error, hard scenario", path=error_path)
print(f"wrote {output} and {error_path}")
