"""Every field of every estimator's Options is reachable under one name from Python (the Options keyword, and
options.NESTED.NAME for a nested struct's field), the command line (`accelid estimate` --FLAG, --NESTED-NAME)
and evaluate (METHOD.NAME, METHOD.NESTED.NAME), with the same default.

The rows come from the C++ option tables (accelid.option_table), numbers, booleans and words (an enum, a string
in Python) alike, so a field added to a table is checked here without editing this test; a field missing from
a table is caught by the field lists of each Options class. A row without a flag says why (no_flag).
"""

import math
import re
import subprocess

import pytest

import accelid

OPTIONS = {"kalman": accelid.KalmanFilterOptions, "lsq": accelid.SlidingLsqOptions,
           "adaline": accelid.AdalineOptions, "adaptive": accelid.AdaptiveEkfOptions,
           "window-fit": accelid.WindowFitOptions}
# Flags whose value on the command line is not the member's (documented in docs/cli.md): no default check.
CLI_BY_HAND = {"--sigma", "--window", "--window-periods", "--memory-periods", "--memory-s"}
# Evaluate keys the evaluation sets itself (sweep.hpp), and keys that are another key's setting.
SET_BY_EVALUATION = {"kalman.sigma", "kalman.a_max", "lsq.window", "lsq.sigma", "adaline.window", "adaline.sigma",
                     "adaline.gamma", "adaline.eps", "adaline.init", "adaptive.noise_std", "window_fit.window",
                     "window_fit.window_periods"}
FLAT_ALIASES = {"kalman.q_r": "kalman_q_r", "adaptive.alpha_p_walk": "adaptive_alpha_p_walk"}
# Kebab-case flags that are not the field's name: the noise std (--sigma everywhere) and the ADALINE's online
# eps (--online-eps: `accelid train --eps` is the training one).
RENAMED = {("noise_std", "--sigma"), ("eps", "--online-eps")}


def same(a, b):
    return (isinstance(a, float) and math.isnan(a) and math.isnan(b)) or a == b


def rows_of(method, kinds=None):
    return [r for r in accelid.option_table(method) if kinds is None or r["kind"] in kinds]


def value_of(options, name):
    """options.NAME, or options.NESTED.NAME."""
    for part in name.split("."):
        options = getattr(options, part)
    return options


def as_python(row, value):
    return value if row["kind"] == "word" else float(value)


def expected_flag(name):
    """--name in kebab-case; NESTED.NAME: --NESTED-NAME, without repeating NESTED (search.search_step)."""
    if "." in name:
        nested, field = name.split(".")
        name = field if field.startswith(nested + "_") else nested + "_" + field
    return "--" + name.replace("_", "-")


@pytest.fixture(scope="module")
def estimate_help(cli):
    return subprocess.run([cli, "estimate", "--help"], capture_output=True, text=True, check=True).stdout


def cli_default(help_text, flags):
    """The default CLI11 prints after the option's names and type (None if the option has none)."""
    m = re.search(r"^\s*" + re.escape(flags) + r"(?=[ =\n])(?: (?:FLOAT|INT|BOOLEAN|TEXT(?::\{[^}]*\})?))?"
                  r"(?:=(\S+)| \[(\S+)\])?", help_text, re.M)
    assert m, f"{flags} is not an option of `accelid estimate`"
    return m.group(1) or m.group(2)


@pytest.mark.parametrize("method", sorted(OPTIONS))
def test_every_field_is_a_row(method):
    names = [r["name"] for r in rows_of(method)]
    assert len(names) == len(set(names))
    assert set(OPTIONS[method]._fields) == {n.split(".")[0] for n in names}, method
    # A nested struct's fields are its rows.
    for nested in {n.split(".")[0] for n in names if "." in n}:
        inner = type(getattr(OPTIONS[method](), nested))
        assert set(inner._fields) == {n.split(".")[1] for n in names if n.startswith(nested + ".")}


@pytest.mark.parametrize("method", sorted(OPTIONS))
def test_python_keyword_has_the_table_default(method):
    for row in rows_of(method, {"real", "integer", "bool", "word"}):
        value = value_of(OPTIONS[method](), row["name"])
        assert same(as_python(row, value), row["default"]), (method, row["name"], value, row["default"])
        # the keyword sets it (a nested field through its struct's keyword)
        if "." in row["name"]:
            nested, field = row["name"].split(".")
            inner = type(getattr(OPTIONS[method](), nested))(**{field: value})
            other = OPTIONS[method](**{nested: inner})
        else:
            other = OPTIONS[method](**{row["name"]: value})
        assert same(as_python(row, value_of(other, row["name"])), row["default"])


@pytest.mark.parametrize("method", sorted(OPTIONS))
def test_a_word_is_a_string_and_another_is_refused_naming_the_field(method):
    for row in rows_of(method, {"word"}):
        words = [w.replace(":N", ":6") for w in row["range"].split(" | ")]
        assert row["default"] in [w.replace(":6", ":" + row["default"].split(":")[-1]) for w in words]
        for word in words:
            assert value_of(OPTIONS[method](**{row["name"]: word}), row["name"]) == word
        with pytest.raises(ValueError, match="^" + row["name"] + " = "):
            OPTIONS[method](**{row["name"]: "no-such-word"})


@pytest.mark.parametrize("method", sorted(OPTIONS))
def test_cli_flag_has_the_table_default(method, estimate_help):
    for row in rows_of(method):
        flags = row["flags"]
        if not flags:
            assert row["no_flag"], (method, row["name"], "has no flag and no reason")
            continue
        names = flags.split(",")
        assert (expected_flag(row["name"]) in names or names[0] in CLI_BY_HAND
                or (row["name"], names[0]) in RENAMED), (method, flags)
        if names[0] in CLI_BY_HAND:
            cli_default(estimate_help, names[0])
            continue
        shown = cli_default(estimate_help, flags)
        if flags == "--diffuse":  # a switch: absent = false
            assert shown is None
        elif row["kind"] == "bool":
            assert shown == ("true" if row["default"] else "false"), (flags, shown)
        elif row["kind"] == "word":
            assert shown == row["default"], (flags, shown)
        else:
            assert shown is not None and same(float(shown), row["default"]), (flags, shown, row["default"])


@pytest.mark.parametrize("method", sorted(OPTIONS))
def test_evaluate_key_has_the_table_default(method):
    keys = set(accelid.numeric_evaluation_keys())
    for row in rows_of(method, {"real", "integer", "bool"}):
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


@pytest.mark.parametrize("method", sorted(OPTIONS))
def test_a_word_key_reaches_its_parser(cli, method):
    # Refused before anything runs: the key exists and its value goes to the field's parser.
    for row in rows_of(method, {"word"}):
        key = row["evaluate_key"]
        if key in SET_BY_EVALUATION:
            continue
        r = subprocess.run([cli, "evaluate", "--methods", method, "--runs", "1", "--set", key + "=no-such-word"],
                           capture_output=True, text=True)
        assert r.returncode == 2 and key in r.stderr and row["name"].split(".")[-1] + " = 'no-such-word'" in r.stderr, \
            (key, r.stderr)


def test_a_word_key_sets_its_field(cli):
    base = [cli, "evaluate", "--methods", "kalman", "--runs", "1", "--set", "duration=200", "--set", "ar1_tau=30",
            "--set", "ar1_sigma=2"]
    a = subprocess.run(base, capture_output=True, text=True, check=True).stdout
    b = subprocess.run(base + ["--set", "kalman.noise_model=ar1"], capture_output=True, text=True, check=True).stdout
    assert a != b


def test_a_whole_number_flag_names_the_flag(cli):
    # A whole-number value refused as it is parsed (below the least, `--step-budget 2`) is named by the flag
    # typed, not by the field.
    checked = 0
    for method in OPTIONS:
        for row in rows_of(method, {"integer"}):
            flag = row["flags"].split(",")[0]
            least = re.match(r"(?:0 or )?\[(-?\d+),", row["range"])
            if not flag or flag in CLI_BY_HAND or not least:
                continue
            below = int(least.group(1)) - 1
            if below == 0 and row["range"].startswith("0 or"):
                below = 1
            r = subprocess.run([cli, "estimate", "--method", method, flag, str(below), "-"], input="",
                               capture_output=True, text=True)
            assert r.returncode == 2, (flag, r.stderr)
            assert r.stderr.startswith("accelid: " + flag + " = " + str(below)), (flag, r.stderr)
            checked += 1
    assert checked >= 5
