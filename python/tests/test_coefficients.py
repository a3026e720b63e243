"""Coefficient, response and Cramer-Rao helpers (mirrors tests/lsq_coefficients_test.cpp and the CRLB cases of
tests/evaluate_monte_carlo_test.cpp)."""

import math

import numpy as np
import pytest

import accelid

EPS = np.finfo(float).eps


@pytest.mark.parametrize("window,periods", [(20, 1), (40, 2), (61, 3), (126, 2)])
def test_whole_periods_undamped_are_a_moving_average_and_a_quadrature_filter(window, periods):
    # LsqCoefficients.WholePeriodsUndampedAreAMovingAverageAndAQuadratureFilter: over m whole turns the columns
    # of H are orthogonal, H^T H = diag(K, K/2, K/2), so l_P = 1/K, l_C = (2/K) sin(w tau), l_S = (2/K) cos(w tau).
    # The QR's rounding is a few eps per entry times the number of operations (~K): 10 K eps of the largest entry.
    omega0 = 0.1
    p = accelid.OscillatorParameters(omega0=omega0, xi=0.0, dt=2 * math.pi * periods / (window * omega0))
    c = accelid.lsq_coefficients(p, window)
    assert c.rank == 3 and c.full_rank and c.window == window
    tau = (np.arange(window) - window + 1) * p.dt
    expected = np.vstack([np.full(window, 1.0 / window), 2.0 / window * np.sin(omega0 * tau),
                          2.0 / window * np.cos(omega0 * tau)])
    assert np.max(np.abs(c.rows - expected)) <= 10 * window * EPS * (2.0 / window)
    assert accelid.lsq_inflation(c) == pytest.approx(1.0, abs=1e-12)
    assert accelid.lsq_crlb(c, 2.0) == pytest.approx(2.0 / math.sqrt(window), rel=1e-12)
    # H_P(0) = 1 (sum l_P = 1) and H_P(i w) = 0: the model's own oscillation is annihilated.
    response = accelid.lsq_frequency_response(c, p.dt, [0.0, omega0])
    assert abs(response[0] - 1.0) <= 1e-12 and abs(response[1]) <= 1e-12
    summary = accelid.summarise_lsq_window(p, c)
    assert summary["window"] == window and summary["periods"] == pytest.approx(periods, rel=1e-12)


def test_coefficients_are_the_pseudo_inverse_of_the_design_matrix():
    p = accelid.OscillatorParameters(omega0=0.1, xi=0.005, dt=1.0)
    h = accelid.lsq_design_matrix(p, 40)
    c = accelid.lsq_coefficients(p, 40)
    # A second formulation: numpy's SVD pseudo-inverse. kappa(H) is ~10 here, so both agree to ~1e-14.
    np.testing.assert_allclose(c.rows, np.linalg.pinv(h), atol=1e-13 * np.abs(c.rows).max())
    np.testing.assert_allclose(c.unit_covariance(), np.linalg.inv(h.T @ h), rtol=1e-10)
    with pytest.raises(ValueError, match="window"):
        accelid.lsq_coefficients(p, 2)
    default = accelid.OscillatorParameters()
    periods = accelid.lsq_window_from_periods(default, 2.0)
    assert periods == round(2 * 2 * math.pi / (default.damped_rate() * default.dt)) == 1258


def test_known_parameter_crlb_is_the_least_squares_bound():
    # crlb.hpp: with w0, xi known the bound is sigma ||l_P|| of the reference window of the TRUE parameters,
    # and the J^T J bound on its first three columns is the same number (the linear model's Fisher matrix).
    s = accelid.Scenario.default()
    bounds = accelid.cramer_rao_bounds(s, 2.0)
    assert bounds.window == 1258 and bounds.sigma == s.sigma  # 2 damped periods of the true element
    c = accelid.lsq_coefficients(s.true_parameters(), bounds.window)
    assert bounds.known == pytest.approx(accelid.lsq_crlb(c, s.sigma), rel=1e-12)
    basis = accelid.oscillation_basis(s.true_parameters())
    j = accelid.damped_sinusoid_jacobian(basis, s.dt, bounds.window, 1000.0, 500.0)
    assert j.shape == (1258, 5)
    assert accelid.crlb_first_parameter(j[:, :3], s.sigma) == pytest.approx(bounds.known, rel=1e-10)
    # docs/theory.md 3.3: estimating w0 and xi too costs about 9 % for a 2-period window.
    print(f"CRLB known {bounds.known:.5f}\", unknown {bounds.unknown:.5f}\", inflation {bounds.inflation:.4f}")
    assert 1.0 < bounds.inflation < 1.2
    with pytest.raises(ValueError, match="window_periods"):
        accelid.cramer_rao_bounds(s, 0.0)


def test_amplitude_origin_shifts_round_trip():
    p = accelid.OscillatorParameters(omega0=0.1, xi=0.005, dt=0.1)
    basis = accelid.oscillation_basis(p)
    t = np.array([0.0, 10.0, 123.4])
    c, s = accelid.amplitudes_at_absolute_origin(basis, t, np.array([3.0, 1.0, -2.0]), np.array([1.0, 2.0, 0.5]))
    # At t = 0 nothing moves; elsewhere M(-t)^T applied to the current-time amplitudes.
    assert (c[0], s[0]) == (3.0, 1.0)
    m = accelid.basis_shift(basis, -t[2])
    np.testing.assert_allclose([c[2], s[2]], m.T @ np.array([-2.0, 0.5]), rtol=1e-14)
