"""Builds the `accelid` Python package: the pure-Python files of python/accelid and the pybind11 extension
accelid._core, compiled by the project's CMake (python/CMakeLists.txt), so the extension is built exactly as
`cmake --preset release` builds it. Used by `pip install --no-build-isolation .` (pyproject.toml).

Environment:
  ACCELID_BUILD_DIR    CMake build directory to use. If it is already configured (CMakeCache.txt), it is only
                       built (`--target accelid_python`), e.g. ACCELID_BUILD_DIR=build/release reuses the
                       release build; otherwise it is configured here (default: a directory under build/).
  ACCELID_CMAKE_ARGS   extra arguments for the configure step (split like a shell command line).
  CMAKE_BUILD_PARALLEL_LEVEL   build jobs (default 2).
ccache is used when it is on PATH and CMAKE_CXX_COMPILER_LAUNCHER is not set.
"""

import os
import re
import shlex
import shutil
import subprocess
import sys
from pathlib import Path

from setuptools import Extension, setup
from setuptools.command.build_ext import build_ext

ROOT = Path(__file__).resolve().parent

try:  # pip's "invalid command 'bdist_wheel'" otherwise, which does not say what is missing
    import wheel  # noqa: F401
except ImportError:
    raise SystemExit(f"accelid setup.py: {sys.executable} cannot import 'wheel': make the virtual environment with "
                     "Debian's /usr/bin/python3 (packages python3-wheel, python3-setuptools), e.g. "
                     "`/usr/bin/python3 -m venv --system-site-packages v`")


def project_version():
    text = (ROOT / "CMakeLists.txt").read_text()
    match = re.search(r"project\(accelid\s+VERSION\s+([0-9.]+)", text)
    if not match:
        raise RuntimeError("CMakeLists.txt: no `project(accelid VERSION x.y.z)` line")
    return match.group(1)


class CMakeExtension(Extension):
    def __init__(self, name):
        super().__init__(name, sources=[])


class CMakeBuild(build_ext):
    def build_extension(self, ext):
        if shutil.which("cmake") is None:
            raise RuntimeError("cmake was not found: run `bash scripts/install-deps` (Debian package cmake)")
        given = os.environ.get("ACCELID_BUILD_DIR")
        build_dir = Path(given).resolve() if given else Path(self.build_temp).resolve() / "cmake"
        if not (build_dir / "CMakeCache.txt").exists():
            self.configure(build_dir)
        jobs = os.environ.get("CMAKE_BUILD_PARALLEL_LEVEL", "2")
        self.run_command_line(["cmake", "--build", str(build_dir), "--target", "accelid_python", "-j", jobs])
        built = sorted((build_dir / "python" / "accelid").glob("_core*.so"))
        if not built:
            raise RuntimeError(f"the build did not produce accelid/_core*.so in {build_dir / 'python'}")
        target = Path(self.get_ext_fullpath(ext.name))
        target.parent.mkdir(parents=True, exist_ok=True)
        shutil.copyfile(built[-1], target)

    def configure(self, build_dir):
        # The release preset's settings (CMakePresets.json), without the tests, benchmarks and command line.
        args = ["cmake", "-S", str(ROOT), "-B", str(build_dir), "-DCMAKE_BUILD_TYPE=Release",
                "-DCMAKE_CXX_FLAGS_RELEASE=-O3 -DNDEBUG", "-DACCELID_PYTHON=ON", "-DACCELID_BUILD_TESTS=OFF",
                "-DACCELID_BUILD_BENCHMARKS=OFF", "-DACCELID_BUILD_SOAK=OFF", "-DACCELID_BUILD_APPS=OFF",
                # The interpreter pip runs (a venv's python) is the one the extension is built for.
                f"-DPython_EXECUTABLE={sys.executable}"]
        if shutil.which("ninja"):
            args += ["-G", "Ninja"]
        if shutil.which("ccache") and "CMAKE_CXX_COMPILER_LAUNCHER" not in os.environ:
            args.append("-DCMAKE_CXX_COMPILER_LAUNCHER=ccache")
        args += shlex.split(os.environ.get("ACCELID_CMAKE_ARGS", ""))
        self.run_command_line(args)

    @staticmethod
    def run_command_line(args):
        print("accelid setup.py:", " ".join(shlex.quote(a) for a in args), flush=True)
        subprocess.run(args, check=True)


setup(
    version=project_version(),
    packages=["accelid"],
    package_dir={"": "python"},
    ext_modules=[CMakeExtension("accelid._core")],
    cmdclass={"build_ext": CMakeBuild},
    zip_safe=False,
)
