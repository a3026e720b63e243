"""ADALINE training through the bindings (mirrors tests/adaline_training_test.cpp, docs/theory.md 3.5)."""

import math

import numpy as np

import accelid

WINDOW = 126  # 2 periods of the default element at dt = 1 s
TRUE = accelid.OscillatorParameters(omega0=0.1, xi=0.005, dt=1.0)
WRONG = accelid.OscillatorParameters(omega0=0.105, xi=0.005, dt=1.0)  # w0 5 % off


def synthetic_set(params, count, rng):
    """`count` noise-free windows of the linear model: alpha_P ~ U(-1000, 1000), amplitude at the newest sample
    ~ U(500, 1500), phase ~ U(0, 2 pi); references (alpha_P, alpha_C, alpha_S) at the newest sample."""
    h = accelid.lsq_design_matrix(params, WINDOW)
    p = rng.uniform(-1000.0, 1000.0, count)
    amplitude = rng.uniform(500.0, 1500.0, count)
    phase = rng.uniform(0.0, 2.0 * math.pi, count)
    references = np.column_stack([p, amplitude * np.cos(phase), amplitude * np.sin(phase)])
    windows = references @ h.T
    out = accelid.TrainingSet(WINDOW)
    for window, reference in zip(windows, references):
        assert out.add_window(window, reference)
    return out


def noise_free_trainer(epochs):
    return accelid.AdalineTrainer(gamma=0.5, max_epochs=epochs, patience=epochs, sigma_dk=1e-150)


def test_noise_free_training_from_zero_converges_to_the_least_squares_rows(seed_for):
    # docs/theory.md 3.5.1: noise-free windows lie in span(H); NLMS from zero converges to the minimum-norm solution
    # of H^T l_i = e_i, which is row i of the LS pseudo-inverse. 100 epochs x 200 windows = 2e4 updates; the
    # C++ test (and docs/theory.md 3.5) asks 1e-10 of entries of size ~1/K, ~2/K.
    rng = np.random.default_rng(seed_for(511))
    training, validation = synthetic_set(TRUE, 200, rng), synthetic_set(TRUE, 50, rng)
    start = accelid.initial_weights(TRUE, WINDOW, "zero")
    assert not start.any()
    weights, result = noise_free_trainer(100).train(start, training, validation)
    lsq = accelid.lsq_coefficients(TRUE, WINDOW).rows
    deviation = np.max(np.abs(weights - lsq))
    print(f"max |l - l_LS| = {deviation:.3g} after {result.updates} updates, reason {result.reason}")
    assert result.status == accelid.Status.OK
    assert result.neurons == ("alpha_p", "alpha_c", "alpha_s")
    assert result.updates <= 20000
    assert deviation <= 1e-10
    assert not start.any(), "train() works on a copy"


def test_training_removes_the_bias_of_a_five_percent_frequency_error(seed_for):
    # docs/theory.md 3.5.2: from the LS rows of a 5 %-wrong w0, trained on the true element, the worst-case bias per
    # unit amplitude (about |eps| = 0.05 before) drops by 1000x while the noise gain ||l_P|| moves by < 1 % and
    # the DC gain stays 1 (every window constrains l^T 1 = 1).
    rng = np.random.default_rng(seed_for(512))
    training, validation = synthetic_set(TRUE, 500, rng), synthetic_set(TRUE, 100, rng)
    start = accelid.initial_weights(WRONG, WINDOW)
    basis = accelid.oscillation_basis(TRUE)
    before = accelid.oscillation_leakage(start[0], basis, TRUE.dt)
    progress = []
    weights, result = noise_free_trainer(10).train(start, training, validation, progress=progress.append)
    after = accelid.oscillation_leakage(weights[0], basis, TRUE.dt)
    gain = np.linalg.norm(weights[0]) / accelid.lsq_coefficients(TRUE, WINDOW).noise_gain()
    print(f"worst-case bias per unit amplitude {before:.3g} -> {after:.3g}, noise gain / LS - 1 = {gain - 1:.2g}")
    assert before >= 0.03
    assert after <= before / 1000.0
    assert abs(gain - 1.0) <= 0.01
    assert abs(weights[0].sum() - 1.0) <= 1e-9
    assert [p["epoch"] for p in progress] == list(range(result.epochs + 1))  # epoch 0: the start weights
    # The trained weights in an estimator: a noise-free window of the true element gives alpha_P exactly.
    adaline = accelid.Adaline(nominal=WRONG, window=WINDOW, weights=weights)
    h = accelid.lsq_design_matrix(TRUE, WINDOW)
    out = adaline.run(h @ np.array([42.0, 900.0, -700.0]))
    assert abs(out["alpha_p"][-1] - 42.0) <= 1000.0 * after + 1e-9
