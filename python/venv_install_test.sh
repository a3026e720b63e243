#!/usr/bin/env bash
# ctest python.venv_install: `pip install --no-build-isolation .` into a fresh virtual environment (made with
# --system-site-packages: Debian's numpy and setuptools), then `import accelid` from a directory outside the
# source and build trees. --no-index: nothing may be downloaded. Exit 77 (ctest: skipped) without python3-venv.
#   venv_install_test.sh PYTHON SOURCE_DIR BUILD_DIR
# BUILD_DIR (an already configured build) is reused through ACCELID_BUILD_DIR, so the test builds nothing new.
set -euo pipefail
python=$1 source=$2 build=$3
work=$(mktemp -d "${TMPDIR:-/tmp}/accelid-venv-XXXXXX")
trap 'rm -rf "$work"' EXIT
if ! "$python" -m venv --system-site-packages "$work/v" >"$work/venv.log" 2>&1; then
  if grep -q ensurepip "$work/venv.log"; then
    echo "SKIPPED: python3-venv is missing ($python -m venv needs ensurepip): apt-get install python3-venv"
    exit 77
  fi
  cat "$work/venv.log"
  exit 1
fi
ACCELID_BUILD_DIR=$build PIP_NO_INDEX=1 PIP_DISABLE_PIP_VERSION_CHECK=1 \
  "$work/v/bin/pip" install --quiet --no-build-isolation "$source"
cd "$work"
"$work/v/bin/python" - "$work/v" <<'PY'
import sys
from pathlib import Path
import accelid
venv = Path(sys.argv[1]).resolve()
where = Path(accelid.__file__).resolve()
assert venv in where.parents, f"accelid imported from {where}, not from the venv {venv}"
assert Path(accelid._core.__file__).resolve().parent == where.parent, accelid._core.__file__
p = accelid.OscillatorParameters(omega0=0.1, xi=0.0, dt=0.1)
c = accelid.lsq_coefficients(p, 1257)
# L H = I: the alpha_P row reproduces a constant, so its weights sum to 1 (to rounding).
assert c.rank == 3 and abs(sum(c.rows[0]) - 1.0) < 1e-9, (c.rank, sum(c.rows[0]))
import accelid.plot  # noqa: F401  (the pure-Python part is installed too)
print(f"accelid {accelid.__version__} imported from {where.parent}")
PY
