"""quadsun: physics-based simulator of pinhole sun sensors on a quadrant photodiode.

The reference design is the HORYU-IV fine sun sensor (Faizullin et al. 2017). Every function is
the library call the ``quadsun`` command line makes, with numpy arrays in and out; see
docs/python.md for the tour and the result types.

Examples
--------
>>> import quadsun
>>> s = quadsun.scenario("horyu4")    # a shipped scenario, from any folder  # doctest: +SKIP
>>> out = s.simulate()                                   # doctest: +SKIP
>>> out.signals.shape, out.units["signals"]               # doctest: +SKIP
((3721, 4), 'V')
"""
from ._api import (  # noqa: F401
    PIECES,
    UNITS,
    BadKeyError,
    BadTypeError,
    BadValueError,
    Calibration,
    Diagnosis,
    Effect,
    Error,
    FitQuality,
    Flags,
    MissingFileError,
    Region,
    Rejected,
    Results,
    Scenario,
    Signature,
    Status,
    areas,
    calibrate,
    diagnose,
    effects,
    errormap,
    scenario,
    scenarios,
)
from ._quadsun import __version__  # noqa: F401

__all__ = [
    "Error", "BadValueError", "BadTypeError", "BadKeyError", "MissingFileError", "Status",
    "Flags", "Results", "Diagnosis", "FitQuality", "Effect", "Rejected", "Signature", "Region",
    "Scenario", "Calibration", "PIECES", "UNITS", "areas", "calibrate",
    "errormap", "diagnose", "effects", "scenario", "scenarios", "__version__",
]

# The public names belong to the package (reprs, messages and pickling say quadsun.X).
for _name in __all__:
    _obj = globals()[_name]
    if isinstance(_obj, type) or callable(_obj):
        try:
            _obj.__module__ = __name__
        except (AttributeError, TypeError):
            pass
del _name, _obj
