"""quadsun: physics-based simulator of pinhole sun sensors on a quadrant photodiode.

The reference design is the HORYU-IV fine sun sensor (Faizullin et al. 2017). Every function is
the library call the ``quadsun`` command line makes, with numpy arrays in and out; see
docs/python.md for the tour and the result types.

Examples
--------
>>> import quadsun
>>> s = quadsun.Scenario.load("scenarios/horyu4.toml")  # doctest: +SKIP
>>> out = s.simulate()                                   # doctest: +SKIP
>>> out["signals"].shape                                 # doctest: +SKIP
(3721, 4)
"""
from ._quadsun import *  # noqa: F401,F403  (the extension: Scenario, Calibration, areas, ...)
from ._quadsun import __version__  # noqa: F401

# The public names belong to the package (reprs, messages and pickling say quadsun.X).
for _name in ("Error", "Scenario", "Calibration", "areas", "calibrate", "errormap", "diagnose"):
    try:
        globals()[_name].__module__ = __name__
    except (AttributeError, TypeError):  # a builtin that does not allow it
        pass
del _name
