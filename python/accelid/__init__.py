"""accelid: alpha_P (proportional to the acceleration) and the oscillation amplitudes alpha_C, alpha_S of an
oscillating sensitive element, from angle samples -- the C++ library from Python and numpy.

    import accelid
    scenario = accelid.Scenario.hard()
    record = accelid.simulate(scenario, seed=1)                 # dict of numpy arrays: t, alpha, truth
    kalman = accelid.KalmanFilter(scenario.assumed_parameters(), sigma=scenario.sigma)
    out = kalman.run(record["alpha"])                           # dict: alpha_p, alpha_c, ..., status

Every estimator has step(sample) (one Estimate) and run(array) (numpy columns filled in C++ with the GIL
released); options are the C++ Options fields, given as keywords or as an Options object. Bad parameters raise
ValueError with the C++ message naming the field; bad files raise CsvError or WeightsFileError (both
accelid.Error, a RuntimeError). Plots: accelid.plot (matplotlib). See docs/python.md.
"""

from ._core import *  # noqa: F401,F403  (the extension defines everything listed in __all__ below)
from ._core import __version__  # noqa: F401
from . import _core

__all__ = [name for name in dir(_core) if not name.startswith("_")]


def _fields_repr(self):
    body = ", ".join(f"{name}={getattr(self, name)!r}" for name in type(self)._fields)
    return f"{type(self).__name__}({body})"


def _fields_dict(self):
    """The fields as a plain dict (nested option objects stay objects)."""
    return {name: getattr(self, name) for name in type(self)._fields}


def _fields_eq(self, other):
    if type(self) is not type(other):
        return NotImplemented
    return all(_same(getattr(self, n), getattr(other, n)) for n in type(self)._fields)


def _same(a, b):
    # NaN defaults (e.g. KalmanFilterOptions.sigma) compare equal to themselves here.
    if isinstance(a, float) and isinstance(b, float) and a != a and b != b:
        return True
    try:
        import numpy
        if isinstance(a, numpy.ndarray) or isinstance(b, numpy.ndarray):
            return numpy.array_equal(a, b, equal_nan=True)
    except ImportError:  # pragma: no cover - numpy is a dependency of the extension
        pass
    return a == b


for _cls in [getattr(_core, _n) for _n in __all__]:
    if isinstance(_cls, type) and hasattr(_cls, "_fields"):
        _cls.__repr__ = _fields_repr
        _cls.to_dict = _fields_dict
        _cls.__eq__ = _fields_eq
        _cls.__hash__ = None

_ESTIMATE_FIELDS = ("alpha_p", "alpha_c", "alpha_s", "alpha_p_std", "nis", "omega0", "omega0_std", "xi", "xi_std",
                    "status")


def _estimate_dict(self):
    return {name: getattr(self, name) for name in _ESTIMATE_FIELDS}


def _estimate_repr(self):
    shown = ", ".join(f"{n}={getattr(self, n)!r}" for n in _ESTIMATE_FIELDS[:-1] if getattr(self, n) == getattr(self, n))
    return f"Estimate({shown}, status={STATUS_NAMES[int(self.status)]})"


Estimate.to_dict = _estimate_dict  # noqa: F405
Estimate.__repr__ = _estimate_repr  # noqa: F405
def _crlb_repr(self):
    return (f"CramerRaoBounds(window={self.window}, periods={self.periods:.4g}, sigma={self.sigma!r}, "
            f"known={self.known!r}, unknown={self.unknown!r})")


CramerRaoBounds.__repr__ = _crlb_repr  # noqa: F405


# The exceptions are shown as accelid.CsvError etc. (they are created in the extension module).
for _exception in (CsvError, WeightsFileError, ScenarioFileError):  # noqa: F405
    _exception.__module__ = __name__
del _exception


def status_name(code):
    """The CSV word of a status code (an accelid.Status or one entry of a run()'s `status` array)."""
    return STATUS_NAMES[int(code)]  # noqa: F405


__all__ += ["status_name"]
del _cls
