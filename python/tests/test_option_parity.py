"""Every field of every estimator's Options is reachable under one name from Python (the Options keyword), the
command line (`accelid estimate` --FLAG) and evaluate (METHOD.NAME), with the same default.

The rows come from the C++ option tables (accelid.option_table), so a field added to a table is checked here
without editing this test; a field missing from a table is caught by the field count of each Options class.
"""

import math
import re
import subprocess

import pytest

import accelid

OPTIONS = {"kalman": accelid.KalmanFilterOptions, "lsq": accelid.SlidingLsqOptions,
           "adaline": accelid.AdalineOptions, "adaptive": accelid.AdaptiveEkfOptions,
           "window-fit": accelid.WindowFitOptions}
# Fields that are not numbers or booleans: set by hand (their own parsers), with their own flags.
BY_HAND = {"kalman": {"model": "--model", "phi": "--phi"}, "lsq": {"form": "--form", "gaps": "--gaps"},
           "adaline": {"nominal": "--weights", "init": None}, "adaptive": {"fit": None},
           "window-fit": {"search": None}}
for _fields in BY_HAND.values():
    _fields["noise_model"] = "--noise-model"  # an enum of every method (noise_model.hpp)
# Flags whose value on the command line is not the member's (documented in docs/cli.md): no default check.
CLI_BY_HAND = {"--sigma", "--window", "--window-periods", "--memory-periods", "--memory-s"}
# Evaluate keys the evaluation sets itself (sweep.hpp), and keys that are another key's setting.
SET_BY_EVALUATION = {"kalman.sigma", "kalman.a_max", "lsq.window", "lsq.sigma", "adaline.window", "adaline.sigma",
                     "adaline.gamma", "adaline.eps", "adaptive.noise_std", "window_fit.window",
                     "window_fit.window_periods"}
FLAT_ALIASES = {"kalman.q_r": "kalman_q_r", "adaptive.alpha_p_walk": "adaptive_alpha_p_walk"}


def same(a, b):
    return (isinstance(a, float) and math.isnan(a) and math.isnan(b)) or a == b


@pytest.fixture(scope="module")
def estimate_help(cli):
    return subprocess.run([cli, "estimate", "--help"], capture_output=True, text=True, check=True).stdout


def cli_default(help_text, flags):
    """The `=DEFAULT` CLI11 prints after the option's names (None if the option has none)."""
    m = re.search(r"^\s*" + re.escape(flags) + r"(?=[ =\n])(?: (?:FLOAT|INT|BOOLEAN))?(?:=(\S+))?", help_text, re.M)
    assert m, f"{flags} is not an option of `accelid estimate`"
    return m.group(1)


@pytest.mark.parametrize("method", sorted(OPTIONS))
def test_every_field_is_a_row(method):
    rows = accelid.option_table(method)
    names = [r["name"] for r in rows]
    assert len(names) == len(set(names))
    assert set(OPTIONS[method]._fields) == set(names) | set(BY_HAND[method]), method


@pytest.mark.parametrize("method", sorted(OPTIONS))
def test_python_keyword_has_the_table_default(method):
    for row in accelid.option_table(method):
        value = getattr(OPTIONS[method](), row["name"])
        assert same(float(value), row["default"]), (method, row["name"], value, row["default"])
        # the keyword sets it
        other = OPTIONS[method](**{row["name"]: value})
        assert same(float(getattr(other, row["name"])), row["default"])


@pytest.mark.parametrize("method", sorted(OPTIONS))
def test_cli_flag_has_the_table_default(method, estimate_help):
    for row in accelid.option_table(method):
        flags = row["flags"]
        assert flags, (method, row["name"], "has no flag")
        names = flags.split(",")
        # The flag is the name in kebab-case, but for the noise std (--sigma everywhere) and the ADALINE's
        # online eps (--online-eps: `accelid train --eps` is the training one).
        assert ("--" + row["name"].replace("_", "-") in names or names[0] in CLI_BY_HAND
                or (row["name"], names[0]) in {("noise_std", "--sigma"), ("eps", "--online-eps")}), (method, flags)
        if names[0] in CLI_BY_HAND:
            cli_default(estimate_help, names[0])
            continue
        shown = cli_default(estimate_help, flags)
        if flags == "--diffuse":  # a switch: absent = false
            assert shown is None
        elif row["kind"] == "bool":
            assert shown == ("true" if row["default"] else "false"), (flags, shown)
        else:
            assert shown is not None and same(float(shown), row["default"]), (flags, shown, row["default"])


@pytest.mark.parametrize("method", sorted(OPTIONS))
def test_evaluate_key_has_the_table_default(method):
    keys = set(accelid.numeric_evaluation_keys())
    for row in accelid.option_table(method):
        key = row["evaluate_key"]
        if key in SET_BY_EVALUATION:
            assert key not in keys
            continue
        assert key in keys, key
        setting = FLAT_ALIASES.get(key)
        mo = accelid.MethodOptions()
        if setting is not None:
            assert same(float(getattr(mo, setting)), row["default"]), key


def test_an_evaluate_key_sets_its_field(cli, tmp_path):
    # adaptive.memory_periods reaches the adaptive estimator: a shorter memory gives another result.
    base = [cli, "evaluate", "--methods", "adaptive", "--runs", "1", "--set", "duration=200"]
    a = subprocess.run(base, capture_output=True, text=True, check=True).stdout
    b = subprocess.run(base + ["--set", "adaptive.memory_periods=0.5"], capture_output=True, text=True,
                       check=True).stdout
    assert a != b
    refused = subprocess.run(base + ["--set", "lsq.sigma=1"], capture_output=True, text=True)
    assert refused.returncode == 2 and "lsq.sigma is set by the scenario's sigma" in refused.stderr
