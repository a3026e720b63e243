"""Parameters, scenarios and the simulator through the bindings (mirrors tests/scenario_test.cpp,
tests/simulator_test.cpp, tests/parameters_test.cpp)."""

import copy
import math
import pickle

import numpy as np
import pytest

import accelid


def test_parameters_validate_and_name_the_field():
    p = accelid.OscillatorParameters(omega0=0.1, xi=0.005, dt=0.1)
    assert p.damped_rate() == pytest.approx(math.sqrt(0.1 ** 2 - 0.005 ** 2), rel=1e-15)
    assert p.samples_per_period() == pytest.approx(2 * math.pi / (p.damped_rate() * 0.1), rel=1e-15)
    with pytest.raises(ValueError, match=r"omega0 = -1 is out of range"):
        accelid.OscillatorParameters(omega0=-1.0)
    with pytest.raises(ValueError, match="units"):
        accelid.OscillatorParameters(units="furlong")
    assert accelid.radians_per_unit("arcsec") == math.pi / 648000


def test_scenario_keys_are_attributes_with_the_set_semantics():
    s = accelid.Scenario.hard()
    assert s.name == "hard" and s.xi == 0.0075 and s.assumed_omega0 == 0.098
    assert tuple(accelid.Scenario.keys()) == type(s)._fields
    s.sigma = 0.25
    s.set("duration", 120)
    s.set("units", "deg")
    s.set("amplitude_deg", "2.5")
    assert (s.sigma, s.duration, s.units, s.amplitude_deg) == (0.25, 120.0, "deg", 2.5)
    assert s.get("duration") == 120.0
    # A number is passed in its shortest round-trip form, so the value is exact.
    s.phase = 0.1 + 0.2
    assert s.phase == 0.1 + 0.2
    with pytest.raises(ValueError, match="unknown scenario key 'sigmaa'"):
        s.set("sigmaa", 1.0)
    with pytest.raises(ValueError, match="equilibrium"):
        s.equilibrium = "sideways"
    with pytest.raises(ValueError, match="duration"):
        s.set("duration", "ten")
    clone = copy.deepcopy(s)
    clone.sigma = 3.0
    assert s.sigma == 0.25
    assert pickle.loads(pickle.dumps(s)) == s


def test_scenario_files_name_the_file_and_line(tmp_path):
    good = tmp_path / "s.toml"
    good.write_text('base = "hard"\nsigma = 0.5\n')
    s = accelid.Scenario.from_toml(good)
    assert (s.sigma, s.xi) == (0.5, 0.0075)
    bad = tmp_path / "bad.toml"
    bad.write_text("sigma = 1.0\nomega0 = -2\n")
    with pytest.raises(ValueError, match="omega0"):
        accelid.Scenario.from_toml(bad).validate()
    with pytest.raises(RuntimeError, match="neither a built-in"):
        accelid.Scenario.load(str(tmp_path / "missing.toml"))
    with pytest.raises(ValueError, match="<text>:2"):
        accelid.Scenario.from_toml_text("sigma = 1\nnope = 3\n", "<text>")


def test_simulate_returns_every_column_without_copies(seed_for):
    seed = seed_for(7)
    s = accelid.Scenario.default()
    s.duration = 60.0
    record = accelid.simulate(s, seed)
    columns = ["t", "alpha", "alpha_p_true", "alpha_zm_true", "alpha_c_true", "alpha_s_true", "omega0_true",
               "xi_true", "alpha_p_accel_true", "noise_true"]
    assert list(record) == columns
    for name in columns:
        a = record[name]
        assert a.dtype == np.float64 and a.shape == (s.sample_count(),), name
        assert not a.flags.owndata, f"{name}: the C++ vector should be handed over, not copied"
    assert record["t"][1] == s.dt
    again = accelid.simulate(s, seed)
    assert all(np.array_equal(record[c], again[c]) for c in columns)
    other = accelid.simulate(s, seed + 1)
    assert not np.array_equal(record["alpha"], other["alpha"])
    # The parts add up: alpha* = alpha_P(t) + R_th + a + noise (k2 = 0, no harmonic in the default scenario).
    total = record["alpha_p_true"] + record["alpha_zm_true"] + record["noise_true"]
    assert np.max(np.abs(record["alpha"] - total)) <= 1e-12 * np.max(np.abs(record["alpha"]))


def test_small_amplitude_record_is_the_closed_form_damped_solution():
    # tests/simulator_test.cpp: for A -> 0 the sin(a) of equation (1) is a, and the solution is
    # a(t) = e^{-xi t} (a0 cos wt + (a0' + xi a0) / w sin wt). At A = 1e-3 deg (1.7e-5 rad) the amplitude's own
    # frequency shift is A^2 / 16 = 2e-11, i.e. 2e-10 of the amplitude over 10 rad of phase; the integrator's
    # tolerance is 1e-12 relative. 1e-8 of the amplitude leaves a wide margin above both.
    s = accelid.Scenario.default()
    s.duration, s.amplitude_deg, s.sigma = 100.0, 1e-3, 0.0
    r = accelid.simulate(s, 1)
    amplitude = 3.6  # 1e-3 deg in arcsec
    a0, a0_dot = amplitude * math.sin(s.phase), amplitude * s.omega0 * math.cos(s.phase)
    w = math.sqrt(s.omega0 ** 2 - s.xi ** 2)
    t = r["t"]
    expected = np.exp(-s.xi * t) * (a0 * np.cos(w * t) + (a0_dot + s.xi * a0) / w * np.sin(w * t))
    assert np.max(np.abs(r["alpha_zm_true"] - expected)) <= 1e-8 * amplitude
    # Noise-free: alpha* = alpha_P + a, up to the rounding of the simulator's own order of additions.
    assert np.max(np.abs(r["alpha"] - (s.alpha_p + r["alpha_zm_true"]))) <= 4 * np.finfo(float).eps * 110.0


def test_bad_scenario_raises_value_error_naming_the_key():
    s = accelid.Scenario.default()
    s.dt = 0.0
    with pytest.raises(ValueError, match="dt = 0 is out of range"):
        accelid.simulate(s, 1)
