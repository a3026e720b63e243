"""Shared fixtures of the accelid pytest suite (ctest `python.pytest` runs it with PYTHONPATH set to the build
tree, ACCELID_CLI to the command line tool and MPLBACKEND=Agg).

Seeds are fixed and printed (pytest shows them for a failing test); ACCELID_SEED=N overrides every seed, as in
the C++ tests (tests/test_util.hpp).
"""

import os
import shutil

import pytest


def seed_from_env(fallback):
    """ACCELID_SEED if set, else `fallback`; printed so a failure can be reproduced."""
    seed = int(os.environ.get("ACCELID_SEED", fallback))
    print(f"seed = {seed} (override with ACCELID_SEED=N)")
    return seed


@pytest.fixture
def seed_for():
    return seed_from_env


@pytest.fixture(scope="session")
def cli():
    """The `accelid` executable (ACCELID_CLI, else `accelid` on PATH); the CLI tests are skipped without it."""
    path = os.environ.get("ACCELID_CLI") or shutil.which("accelid")
    if not path or not os.path.exists(path):
        pytest.skip("no accelid command line tool: set ACCELID_CLI (ctest does)")
    return path
