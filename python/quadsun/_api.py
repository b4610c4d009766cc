"""The Python API of quadsun over its compiled core ``quadsun._quadsun``.

Every call here is the library call the ``quadsun`` command line makes (python/quadsun_module.cpp
binds them positionally); this layer gives them Python signatures (``inspect.signature`` sees
them), numpydoc docstrings with units, argument checks whose messages name the Python parameter,
exceptions by kind, and result types that keep their units and axes. docs/python.md is the tour.
"""

from __future__ import annotations

import difflib
import enum
import errno
import numbers
import os
import re
import tomllib
from pathlib import Path
from typing import Any, Mapping, Sequence

import numpy as np
import numpy.typing as npt

from . import _quadsun as _core

__all__ = [
    "Error",
    "BadValueError",
    "BadTypeError",
    "BadKeyError",
    "MissingFileError",
    "Status",
    "Flags",
    "UNITS",
    "Results",
    "Diagnosis",
    "FitQuality",
    "Effect",
    "Rejected",
    "Signature",
    "Region",
    "Scenario",
    "Calibration",
    "PIECES",
    "areas",
    "calibrate",
    "errormap",
    "diagnose",
    "effects",
]

PIECES: tuple[str, ...] = tuple(_core.PIECES)

from ._errors import *  # noqa: F401,F403
from ._errors import (_bool, _call, _float, _int, _is_path, _numbers, _path, _recording, _rows,
                      _str, _strings, _threads, _type_name)
from ._results import *  # noqa: F401,F403
from ._results import _results

# ---------------------------------------------------------------------------------------------
# Scenarios.

_KEY_PART = re.compile(r"^([A-Za-z0-9_]+)(?:\[(\d+)\])?$")
_INDEXED = re.compile(r"^([A-Za-z0-9_.]+)\[(\d+)\]$")


def _about_call(e: Error, call: str) -> Error:
    """The core's refusal of an override, as naming the Python call that made it."""
    message = str(e)
    if message.startswith("sets item "):
        # "sets item 'key=value': what" (the override the core names): the call instead
        at = message.find(": ", len("sets item "))
        message = message[at + 2:] if at >= 0 else message
    elif e.file:
        message = re.sub(r"^" + re.escape(e.file) + r"(:\d+)?: ", "", message)
    cls = type(e)
    out = cls(errno.ENOENT, f"{call}: {message}") if cls is MissingFileError else \
        cls(f"{call}: {message}")
    out.file, out.line, out.key, out.nearest = None, None, e.key, e.nearest
    return out


def _write_text(path: Any, text: str) -> None:
    """``text`` into ``path`` through a temporary name, renamed when written."""
    try:
        target = os.fspath(path)
    except TypeError:
        raise BadTypeError(f"path: expected a path (str or os.PathLike), got "
                           f"{_type_name(path)}") from None
    tmp = target + ".tmp"
    try:
        with open(tmp, "w") as f:
            f.write(text)
        os.replace(tmp, target)
    except BaseException:
        if os.path.exists(tmp):
            os.remove(tmp)
        raise


class _Native:
    """A Python object over a core object: copies through ``copy()``, which subclasses define."""

    __slots__ = ("_native",)

    def __copy__(self):
        return self.copy()

    def __deepcopy__(self, memo: dict):
        return self.copy()

    def to_toml(self) -> str:
        """The object's file text: the resolved scenario (every key) or the calibration file."""
        return self._native.to_toml()


class Scenario(_Native):
    """A scenario: the sensor's design, its effect switches, an attitude set and a seed.

    Made with :meth:`load` (a TOML file, as the command line reads it) or :meth:`from_toml`;
    changed with :meth:`set` (as ``--set key=value``), read with :meth:`get`. Scenarios copy
    (``copy.copy``, :meth:`copy`) and pickle (for ``multiprocessing``): both rebuild from the
    file or text and the overrides, in order.

    Examples
    --------
    >>> s = quadsun.Scenario.load("scenarios/horyu4.toml")          # doctest: +SKIP
    >>> s.set("sensor.pinhole_diameter_mm", 1.5).get("sensor.height_mm")   # doctest: +SKIP
    3.16
    """

    __slots__ = ()

    def __init__(self, _native: Any):
        if not isinstance(_native, _core.Scenario):
            raise BadTypeError("Scenario: make one with Scenario.load(path) or "
                               "Scenario.from_toml(text)")
        self._native = _native

    @classmethod
    def load(cls, path: str | os.PathLike[str], sets: Sequence[str] = ()) -> "Scenario":
        """Load a scenario TOML file.

        Parameters
        ----------
        path : str or os.PathLike
            The scenario file (e.g. ``scenarios/horyu4.toml``).
        sets : sequence of str, optional
            Overrides ``"dotted.key=value"`` applied in order, as the command line's ``--set``.

        Returns
        -------
        Scenario

        Raises
        ------
        MissingFileError
            When ``path`` does not exist.
        BadValueError
            A key or value the scenario refuses (file, line and key named).
        """
        return cls(_call(_core.Scenario.load, _path(path, "path"), _strings(sets, "sets")))

    @classmethod
    def from_toml(cls, text: str, name: str = "<string>", sets: Sequence[str] = ()) -> "Scenario":
        """A scenario from TOML text.

        Parameters
        ----------
        text : str
            The scenario's TOML (the format of the files in ``scenarios/``).
        name : str, optional
            Stands for the file in messages.
        sets : sequence of str, optional
            Overrides ``"dotted.key=value"``, as ``--set``.

        Returns
        -------
        Scenario
        """
        return cls(_call(_core.Scenario.from_toml, _str(text, "text"), _str(name, "name"),
                         _strings(sets, "sets")))

    def set(self, key: str, value: Any) -> "Scenario":
        """Override one key, as ``--set key=value``; validated at once.

        Parameters
        ----------
        key : str
            A dotted scenario key, e.g. ``"sensor.height_mm"`` [mm] or
            ``"effects.noise.sigma_V"`` [V] (units as :func:`effects` lists them); one element
            of a list as ``"effects.gain_mismatch.gains[1]"``.
        value : bool, int, float, str, or a sequence of them
            numpy scalars (``np.int64``, ``np.float32``, ``np.bool_``) and arrays are taken as
            their Python values.

        Returns
        -------
        Scenario
            This scenario, so that calls chain. A refused value leaves it unchanged.

        Raises
        ------
        BadKeyError
            (a KeyError) A key the scenario does not have; the message names the nearest keys
            (also as the attribute ``nearest``).
        BadTypeError
            (a TypeError) A value of the wrong type for the key.
        BadValueError
            A value its validator refuses, or a parameter of an effect that is disabled (it
            would change nothing: set ``effects.<name>.enabled`` to True first).

        Notes
        -----
        Every message names this call (``set('sensor.heigth_mm', 4.0): unknown key ...``),
        not the scenario file.
        """
        _str(key, "key")
        if not isinstance(value, (bool, numbers.Number, str, Sequence, np.ndarray, np.generic)):
            raise BadTypeError(
                f"set({key!r}, ...): expected a bool, number, string or list, got "
                f"{_type_name(value)}")
        target, given = key, value
        m = _INDEXED.match(key)
        if m:  # one element of a list: the whole list, that element replaced
            target, index = m.group(1), int(m.group(2))
            current = self.get(target)
            if not isinstance(current, list):
                raise BadKeyError(f"set({key!r}, ...): {target} is not a list")
            if index >= len(current):
                raise BadKeyError(f"set({key!r}, ...): {target} has {len(current)} elements")
            current[index] = value.item() if isinstance(value, np.generic) else value
            value = current
        try:
            _call(self._native.set, target, value)
        except Error as e:
            raise _about_call(e, f"set({key!r}, {given!r})") from None
        return self

    def save(self, path: str | os.PathLike[str]) -> None:
        """Write the resolved scenario (every key, the overrides applied) as a TOML file.

        :meth:`load` of the file gives this scenario; the command line runs it. Written to
        ``path + ".tmp"`` and renamed.

        Parameters
        ----------
        path : str or os.PathLike
            The file to write.
        """
        _write_text(path, self.to_toml())

    def get(self, key: str) -> Any:
        """The value of a dotted key in the resolved scenario (every key, defaults included).

        Parameters
        ----------
        key : str
            E.g. ``"sensor.height_mm"``, ``"effects.noise"`` (a table: a dict),
            ``"effects.gain_mismatch.gains[2]"`` (one element of a list).

        Returns
        -------
        bool, int, float, str, list or dict
            As TOML reads it (units as :func:`effects` lists them).

        Raises
        ------
        BadKeyError
            A key the scenario does not have, naming the keys at the level where it failed
            (the nearest also as the attribute ``nearest``).
        """
        node: Any = tomllib.loads(self.to_toml())
        done = []
        for part in _str(key, "key").split("."):
            m = _KEY_PART.match(part)
            name = m.group(1) if m else part
            if not isinstance(node, dict) or name not in node:
                here = ".".join(done) or "the top level"
                have = ", ".join(sorted(node)) if isinstance(node, dict) else "no keys"
                near = difflib.get_close_matches(name, list(node) if isinstance(node, dict)
                                                 else [], n=3)
                err = BadKeyError(f"{key}: no key '{name}' at {here} (there: {have})")
                err.key = key
                err.nearest = [".".join(done + [n]) for n in near]
                raise err
            node = node[name]
            done.append(name)
            if m and m.group(2) is not None:
                i = int(m.group(2))
                if not isinstance(node, list) or i >= len(node):
                    raise BadKeyError(f"{key}: '{name}' has no element {i}")
                node = node[i]
        return node

    @property
    def name(self) -> str:
        """The scenario's ``name``."""
        return self._native.name()

    @property
    def seed(self) -> int:
        """The noise seed: point k's noise is drawn from (seed, k)."""
        return self._native.seed()

    @property
    def effects(self) -> dict[str, dict[str, Any]]:
        """The effect switches of this scenario, in chain order: name -> its parameters.

        Each value is the switch's table (``enabled`` and its parameters, units as
        :func:`effects` lists them).
        """
        table = tomllib.loads(self.to_toml()).get("effects", {})
        order = [e for e in effects() if e in table]
        return {name: table[name] for name in order}

    def copy(self) -> "Scenario":
        """An independent copy (its later :meth:`set` calls do not change this one)."""
        return Scenario(_core.Scenario.from_state(self._native.state()))

    def __reduce__(self):
        return (_scenario_from_state, (self._native.state(),))

    def __repr__(self) -> str:
        return f"<quadsun.Scenario {self.name!r} from {self._native.source()}>"

    def simulate(
        self,
        sun: npt.ArrayLike | None = None,
        *,
        threads: int = 0,
        areas: bool = True,
    ) -> Results:
        """Run the forward model over the attitude set, or over ``sun``.

        Parameters
        ----------
        sun : array_like, shape (n, 3), optional
            Unit sun vectors in the sensor frame, instead of the scenario's attitude set.
        threads : int, optional
            OpenMP threads (0: OpenMP's default). The results do not depend on it.
        areas : bool, optional
            Also return the ten piece areas of each point.

        Returns
        -------
        Results
            Named as the HDF5 output of ``quadsun simulate``: ``sun`` (n, 3), ``t`` [s],
            ``temp_C`` [degC] (when the set has a temperature), ``alpha_x``, ``alpha_y`` [deg],
            ``signals`` (n, 4) [V] (noise and ADC as switched), ``ideal`` (n, 4) [V],
            ``counts`` (n, 4), ``areas`` (n, 10) [mm^2], ``spot_centre`` (n, 2) [mm], ``x0``,
            ``y0`` (ratios, NaN when dark), ``lit``, ``status`` (:class:`Status` bits);
            ``grid_shape`` for a grid attitude set.

        Raises
        ------
        BadValueError
            A ``sun`` row that is not a unit vector, or an empty attitude set.
        KeyboardInterrupt
            Ctrl-C: the computation stops at its next 256-point chunk.
        """
        s = None if sun is None else _numbers(sun, "sun")
        return _results(_call(self._native.simulate, s, _threads(threads), _bool(areas, "areas")),
                        self.to_toml())


def _scenario_from_state(state: tuple) -> Scenario:
    return Scenario(_core.Scenario.from_state(state))


_SCENARIOS = Path(__file__).resolve().parent / "scenarios"


def scenarios() -> list[str]:
    """The names of the scenarios shipped with the package, for :func:`scenario`.

    Returns
    -------
    list of str
        Sorted names relative to the package's ``scenarios`` folder, without ``.toml``:
        ``"horyu4"``, ``"psd_foresail1"``, ``"diagnosis/grid"``, ...

    Examples
    --------
    >>> "horyu4" in quadsun.scenarios()              # doctest: +SKIP
    True
    """
    if not _SCENARIOS.is_dir():
        return []
    return sorted(p.relative_to(_SCENARIOS).with_suffix("").as_posix()
                  for p in _SCENARIOS.rglob("*.toml"))


def scenario(name: str, sets: Sequence[str] = ()) -> "Scenario":
    """Load a scenario shipped with the package by name, from any working folder.

    Parameters
    ----------
    name : str
        One of :func:`scenarios` (e.g. ``"horyu4"``, ``"diagnosis/grid"``); a trailing ``.toml``
        is accepted.
    sets : sequence of str, optional
        Overrides, as for :meth:`Scenario.load`.

    Returns
    -------
    Scenario

    Raises
    ------
    BadKeyError
        (a KeyError) when no shipped scenario has that name; the message lists the names.

    Examples
    --------
    >>> quadsun.scenario("horyu4").get("sensor.height_mm")   # doctest: +SKIP
    3.16
    """
    if not isinstance(name, str):
        raise BadTypeError(f"scenario: name must be a str, got {type(name).__name__}")
    stem = name[:-5] if name.endswith(".toml") else name
    names = scenarios()
    if stem not in names:
        raise BadKeyError(f"scenario: no shipped scenario {name!r}; the package has: "
                       f"{', '.join(names) if names else 'none (scenarios folder missing)'}")
    return Scenario.load(_SCENARIOS / (stem + ".toml"), sets)


def effects() -> dict[str, list[tuple[str, str, Any]]]:
    """The forward model's keys, grouped by switch, with units and defaults.

    Returns
    -------
    dict
        ``"sensor"`` and ``"irradiance"`` (the design keys), then every effect switch in chain
        order (optics, irradiance, electronics: models/effects.h), each a list of
        ``(key, unit, default)``; ``key`` is the full dotted scenario key for :meth:`Scenario.set`.

    Examples
    --------
    >>> quadsun.effects()["detector_offset"][1]      # doctest: +SKIP
    ('effects.detector_offset.dx_mm', 'mm', 0.0)
    """
    out: dict[str, list[tuple[str, str, Any]]] = {}
    for key, unit, default in _core.sensor_fields():
        parts = key.split(".")
        group = parts[1] if parts[0] == "effects" else parts[0]
        out.setdefault(group, []).append((key, unit, default))
    return out


# ---------------------------------------------------------------------------------------------
# The spot areas.


def areas(
    cx: npt.ArrayLike,
    cy: npt.ArrayLike,
    diameter: float,
    element_size: float = 1.45,
    gap: float = 0.1,
) -> np.ndarray:
    """Exact areas of round spots on the quadrant detector (the forward model's batch kernel).

    Parameters
    ----------
    cx, cy : array_like
        Spot centres [mm] in the detector frame; broadcast against each other as numpy does.
    diameter : float
        Spot (pinhole) diameter [mm].
    element_size, gap : float, optional
        Element side and the gap between elements [mm] (the S4349's 1.45 and 0.1).

    Returns
    -------
    ndarray, shape ``broadcast(cx, cy).shape + (10,)``
        The pieces' areas [mm^2] in the order of :data:`PIECES` (four elements, four gap
        strips, the centre square, outside). Empty in, empty out.

    Raises
    ------
    BadValueError
        A centre that is not finite (its index named), a negative diameter, a bad layout.
    """
    try:
        x, y = np.broadcast_arrays(_numbers(cx, "cx"), _numbers(cy, "cy"))
    except ValueError as e:
        raise BadValueError(f"cx, cy: shapes do not broadcast ({e})") from None
    shape = x.shape
    flat = _call(_core.areas, np.ascontiguousarray(x).reshape(-1),
                 np.ascontiguousarray(y).reshape(-1), _float(diameter, "diameter"),
                 _float(element_size, "element_size"), _float(gap, "gap"))
    return flat.reshape(shape + (10,))


# ---------------------------------------------------------------------------------------------
# Calibration and processing.


class Calibration(_Native):
    """The flight algorithm's calibrated constants (a calibration file).

    Made by :func:`calibrate` or read with :meth:`load`; applied with :meth:`process` (signals
    alone) and :meth:`process_recording`. Pickles and copies through its file text.
    """

    __slots__ = ()

    def __init__(self, _native: Any):
        if not isinstance(_native, _core.Calibration):
            raise BadTypeError("Calibration: make one with quadsun.calibrate(...) or "
                               "Calibration.load(path)")
        self._native = _native

    @classmethod
    def load(cls, path: str | os.PathLike[str]) -> "Calibration":
        """Read a calibration file (``quadsun calibrate --out``).

        Parameters
        ----------
        path : str or os.PathLike
            The calibration file (TOML).

        Returns
        -------
        Calibration

        Raises
        ------
        MissingFileError
            When ``path`` does not exist.
        BadValueError
            Not a calibration file, or a key it refuses (line named).
        """
        return cls(_call(_core.Calibration.load, _path(path, "path")))

    @classmethod
    def from_toml(cls, text: str, name: str = "<string>") -> "Calibration":
        """A calibration from its file's text.

        Parameters
        ----------
        text : str
            What :meth:`to_toml` returns (or a calibration file holds).
        name : str, optional
            Stands for the file in messages.

        Returns
        -------
        Calibration
        """
        return cls(_call(_core.Calibration.from_toml, _str(text, "text"), _str(name, "name")))

    @property
    def algorithm(self) -> str:
        """``poly``, ``poly_gap``, ``poly2d`` or ``lut``."""
        return self._native.algorithm()

    @property
    def k_G(self) -> float:
        """The gap coefficient k_G of eq. (12) (poly_gap; 1 otherwise)."""
        return self._native.k_G()

    @property
    def warnings(self) -> list[str]:
        """What the calibration found wrong with its data (inverted outputs, offset ratios ...)."""
        return list(self._native.warnings())

    @property
    def fit_rms_mm(self) -> float:
        """RMS residual [mm] of the map's fit to the true spot positions (0 for lut)."""
        return self._native.fit_rms_mm()

    def __reduce__(self):
        return (_calibration_from_toml, (self.to_toml(),))

    def save(self, path: str | os.PathLike[str]) -> None:
        """Write the calibration file (what ``quadsun calibrate --out`` writes).

        :meth:`load` reads it back; ``quadsun process`` and ``errormap --calibration`` use it.
        Written to ``path + ".tmp"`` and renamed.

        Parameters
        ----------
        path : str or os.PathLike
            The file to write.
        """
        _write_text(path, self.to_toml())

    def copy(self) -> "Calibration":
        """An independent copy."""
        return _calibration_from_toml(self.to_toml())

    def __repr__(self) -> str:
        return f"<quadsun.Calibration {self.algorithm}>"

    def process(self, signals: npt.ArrayLike, *, threads: int = 0) -> Results | dict:
        """The flight algorithm on signals: sun vectors and angles.

        Parameters
        ----------
        signals : array_like, shape (n, 4) or (4,)
            Channel voltages A, B, C, D [V]; one sample as shape (4,).
        threads : int, optional
            OpenMP threads (0: default).

        Returns
        -------
        Results
            ``sun`` (n, 3), ``alpha_x``, ``alpha_y`` [deg], ``spot_centre`` (n, 2) [mm],
            ``valid``, ``flags`` (:class:`Flags` bits), ``lit``; NaN where no angle. For one
            sample of shape (4,), a dict of its values without the sample axis (``flags`` a
            :class:`Flags`). Empty in (shape (0, 4)), empty out.

        Raises
        ------
        BadValueError
            NaN or inf signals (row and column named), a shape other than (n, 4) or (4,).
        """
        s = _numbers(signals, "signals")
        if s.ndim == 1 and s.shape[0] == 0:
            s = s.reshape(0, 4)
        if not (s.ndim == 2 and s.shape[1] == 4) and s.shape != (4,):
            raise BadValueError(f"signals: expected shape (n, 4) or (4,), got {s.shape}")
        out = _call(self._native.process, s, _threads(threads))
        if s.ndim == 1:
            one = {k: (v.item() if np.ndim(v) == 0 else v) for k, v in out.items()}
            one["flags"] = Flags(one["flags"])
            return one
        return _results(out)

    def process_recording(
        self,
        recording: str | os.PathLike[str] | Mapping[str, Any],
        *,
        radius: float = 5.0,
        threshold: float = 0.1,
        channels: str | Mapping[str, str] | None = None,
        invert: bool = False,
        reference_V: float | None = None,
        where: str | npt.ArrayLike | None = None,
        split: str = "",
        average_repeats: bool = False,
        threads: int = 0,
    ) -> Results:
        """``quadsun process``: the calibration applied to a recording, scored on its truth.

        Parameters
        ----------
        recording : str, os.PathLike, mapping or pandas.DataFrame
            A CSV or HDF5 recording, or its columns in memory: the result arrays
            (``signals`` (n, 4) [V], ``sun`` (n, 3), ``t`` [s] ..., e.g.
            :meth:`Scenario.simulate`'s output) or the file's own names (``A`` .. ``D``,
            ``sun_x`` .. ``sun_z``, ``t``, ``temp_C`` ...).
        radius : float, optional
            Off-axis radius [deg] of the second statistics.
        threshold : float, optional
            Accuracy [deg] of the "FOV at accuracy" statistic.
        channels : dict or str, optional
            The recording's columns of A..D: ``{"A": "V4", "B": "V2", "C": "V3", "D": "V1"}`` or
            ``"A=V4,B=V2,C=V3,D=V1"``; for a file and for columns in memory alike.
        invert, reference_V : bool, float, optional
            Inverted front end: signal = reference_V [V] - raw (``reference_V`` only with
            ``invert``).
        where : str or array_like of bool, optional
            Keep the samples where this muparser expression holds (``"abs(alpha_x_deg) <= 20"``;
            columns in docs/processing.md), or where a boolean mask (one value per sample of a
            recording in memory) is True.
        split : str, optional
            ``"even-odd:COLUMN"`` keeps the odd lines here (the held-out half).
        average_repeats : bool, optional
            Average each run of consecutive samples on one direction into one sample.
        threads : int, optional
            OpenMP threads (0: default).

        Returns
        -------
        Results
            As :meth:`process`, plus ``error`` [deg] per sample (with sun vectors) and ``stats``
            (the command's JSON statistics, a dict).
        """
        rec, channels_text, expression = _recording(recording, channels=channels, where=where)
        return _results(_call(
            self._native.process_recording, rec,
            _float(radius, "radius"), _float(threshold, "threshold"), channels_text,
            _bool(invert, "invert"), _reference(invert, reference_V),
            _rows(expression, split, average_repeats), _threads(threads)))


def _not_applying(condition: bool, why: str, **given: bool) -> None:
    """Refuses the options given (True in ``given``) when ``condition``: they would be ignored."""
    named = [k for k, v in given.items() if v]
    if condition and named:
        raise BadValueError(f"{', '.join(named)}: {why}")


def _reference(invert: Any, reference_V: Any) -> float:
    """The reference voltage of an inverted front end; refused without ``invert``."""
    if reference_V is None:
        return 0.0
    if invert is not True:
        raise BadValueError("reference_V: applies only with invert=True (an inverted front end: "
                            "signal = reference_V - raw)")
    return _float(reference_V, "reference_V")


def _calibration_from_toml(text: str) -> Calibration:
    return Calibration(_core.Calibration.from_toml(text, "<pickled calibration>"))


def _scenario(value: Any) -> Any:
    if not isinstance(value, Scenario):
        raise BadTypeError(f"scenario: expected a quadsun.Scenario, got {_type_name(value)}")
    return value._native


def calibrate(
    scenario: Scenario,
    recording: str | os.PathLike[str] | Mapping[str, Any] | None = None,
    *,
    algorithm: str = "poly",
    order: int | None = None,
    order_2d: int | None = None,
    compensate_saturation: bool = False,
    gap_aware_sum: bool = False,
    saturation_level: float | None = None,
    k: float | None = None,
    k_G: float | None = None,
    channels: str | Mapping[str, str] | None = None,
    invert: bool = False,
    reference_V: float | None = None,
    where: str | npt.ArrayLike | None = None,
    split: str = "",
    average_repeats: bool = False,
    threads: int = 0,
) -> Calibration:
    """``quadsun calibrate``: fit the flight algorithm's constants.

    Parameters
    ----------
    scenario : Scenario
        The sensor design; without ``recording`` also the calibration set (its attitude set,
        simulated with its seed).
    recording : str, os.PathLike or mapping, optional
        Calibrate on a recording with sun vectors: a CSV/HDF5 file or a mapping with ``sun``
        (n, 3) and ``signals`` (n, 4) [V] (e.g. ``scenario.simulate()``).
    algorithm : {"poly", "poly_gap", "poly2d", "lut"}, optional
        The paper's odd polynomial (eq. 13-14), with the gap correction (eq. 3-12), a 2-D
        polynomial with constant and cross terms, or a look-up table on a grid.
    order, order_2d : int, optional
        Odd polynomial order of poly and poly_gap (default 7); 2-D polynomial order of poly2d
        (default 5). Each is refused with the other algorithms.
    compensate_saturation : bool, optional
        Fit the saturation compensation (eq. 19-26).
    gap_aware_sum : bool, optional
        Compensate with U_max at the estimated position instead of a constant (with
        ``compensate_saturation``).
    saturation_level : float, optional
        Saturation detection level [V] (with ``compensate_saturation``); default from the data.
    k : float, optional
        Crosstalk coefficient of eq. (18) (with ``compensate_saturation``); default fitted.
    k_G : float, optional
        Gap coefficient (poly_gap only); default fitted.
    channels, invert, reference_V, where, split, average_repeats
        How to read ``recording`` (see :meth:`Calibration.process_recording`); ``split``
        ``"even-odd:COLUMN"`` keeps the even lines here (the training half).
    threads : int, optional
        OpenMP threads (0: default).

    Returns
    -------
    Calibration
        Its ``warnings`` say what failed in the data's assumptions.

    Raises
    ------
    BadValueError
        Too few samples, an order the data cannot support, an option that does not apply
        (reading options without ``recording``; ``k``, ``saturation_level`` or
        ``gap_aware_sum`` without ``compensate_saturation``; ``order`` with poly2d or lut,
        ``order_2d`` without poly2d, ``k_G`` without poly_gap; ``reference_V`` without
        ``invert``) ...
    """
    _not_applying(recording is None, "apply to a recording; none given (recording=None "
                  "calibrates on the scenario's simulated attitude set)",
                  channels=channels not in (None, ""), invert=invert is True,
                  reference_V=reference_V is not None, where=where is not None and not (
                      isinstance(where, str) and where == ""), split=split != "",
                  average_repeats=average_repeats is True)
    _not_applying(not compensate_saturation, "apply only with compensate_saturation=True",
                  k=k is not None, saturation_level=saturation_level is not None,
                  gap_aware_sum=gap_aware_sum is True)
    name = _str(algorithm, "algorithm")
    _not_applying(name not in ("poly", "poly_gap"), f"applies to poly and poly_gap, not {name}",
                  order=order is not None)
    _not_applying(name != "poly2d", f"applies to poly2d, not {name}",
                  order_2d=order_2d is not None)
    _not_applying(name != "poly_gap", f"applies to poly_gap, not {name}", k_G=k_G is not None)
    if recording is None:
        rec = None
        channels_text, expression = "", ""
    else:
        rec, channels_text, expression = _recording(recording, channels=channels, where=where)
    return Calibration(_call(
        _core.calibrate, _scenario(scenario), rec, name,
        7 if order is None else _int(order, "order"),
        5 if order_2d is None else _int(order_2d, "order_2d"),
        _bool(compensate_saturation, "compensate_saturation"), _bool(gap_aware_sum,
                                                                     "gap_aware_sum"),
        0.0 if saturation_level is None else _float(saturation_level, "saturation_level"),
        -1.0 if k is None else _float(k, "k"), -1.0 if k_G is None else _float(k_G, "k_G"),
        channels_text, _bool(invert, "invert"), _reference(invert, reference_V),
        _rows(expression, split, average_repeats), _threads(threads)))


def errormap(
    scenario: Scenario,
    calibration: Calibration | None = None,
    *,
    algorithm: str | None = None,
    radius: float = 5.0,
    threshold: float = 0.1,
    threads: int = 0,
) -> Results:
    """``quadsun errormap``: the angle error over the scenario's attitude set.

    Parameters
    ----------
    scenario : Scenario
        The sensor and the points of the map (its attitude set).
    calibration : Calibration, optional
        The calibration to map; without it, one is fitted on the scenario with seed + 1.
    algorithm : {"poly", "poly_gap", "poly2d", "lut"}, optional
        The algorithm of that fitted calibration (default ``"poly"``); refused with
        ``calibration`` (the calibration has its own).
    radius : float, optional
        Off-axis radius [deg] of the second statistics.
    threshold : float, optional
        Accuracy [deg] of the "FOV at accuracy" statistic.
    threads : int, optional
        OpenMP threads (0: default).

    Returns
    -------
    Results
        ``alpha_x``, ``alpha_y`` [deg], ``error`` [deg] (NaN without an angle),
        ``estimate_alpha_x``, ``estimate_alpha_y`` [deg], ``flags``, ``status``, ``fine``,
        ``signals`` (n, 4) [V], ``stats`` (dict), ``calibration`` (Calibration); ``grid_shape``
        and :meth:`Results.grid` / :meth:`Results.to_xarray` on a grid.
    """
    if calibration is not None and algorithm is not None:
        raise BadValueError(f"algorithm: {algorithm!r} conflicts with calibration (which is a "
                            f"{calibration.algorithm} calibration): give one of them")
    if calibration is not None and not isinstance(calibration, Calibration):
        raise BadTypeError(f"calibration: expected a quadsun.Calibration, got "
                           f"{_type_name(calibration)}")
    return _results(_call(
        _core.errormap, _scenario(scenario), None if calibration is None else calibration._native,
        _str(algorithm or "poly", "algorithm"), _float(radius, "radius"),
        _float(threshold, "threshold"), _threads(threads)), scenario.to_toml())


def diagnose(
    scenario: Scenario,
    recording: str | os.PathLike[str] | Mapping[str, Any],
    *,
    truthless: bool = False,
    fit_intensity: bool = False,
    effects: Sequence[str] = (),
    noise: float = 0.0,
    max_effects: int = 4,
    significance: float = 10.0,
    channels: str | Mapping[str, str] | None = None,
    invert: bool = False,
    reference_V: float | None = None,
    where: str | npt.ArrayLike | None = None,
    split: str = "",
    average_repeats: bool = False,
    report: str | os.PathLike[str] | None = None,
    threads: int = 0,
) -> Diagnosis:
    """``quadsun diagnose``: where a recording and the model disagree, and which physics explains it.

    Parameters
    ----------
    scenario : Scenario
        The nominal model (what the user believes the sensor is).
    recording : str, os.PathLike, mapping or pandas.DataFrame
        The recording: a file, or its columns in memory (``signals`` (n, 4) [V] or ``A`` ..
        ``D``; ``sun`` (n, 3) or ``sun_x`` .. ``sun_z``, the truth, not needed with
        ``truthless``; ``t`` [s], ``temp_C`` ...).
    truthless : bool, optional
        Telemetry without attitude: each sample's direction is fitted.
    fit_intensity : bool, optional
        Truthless only: also a per-sample signal scale.
    effects : sequence of str, optional
        The library candidates to try (default: all; ``quadsun.effects()`` lists the switches).
    noise : float, optional
        The noise sigma [V] per channel, when known (0: estimated).
    max_effects : int, optional
        Most effects named.
    significance : float, optional
        delta-BIC an effect needs to be added.
    channels, invert, reference_V, where, split, average_repeats
        How to read ``recording`` (see :meth:`Calibration.process_recording`).
    report : str or os.PathLike, optional
        Also write the command's report directory there (report.md, figures, fitted.toml).
    threads : int, optional
        OpenMP threads (0: default).

    Returns
    -------
    Diagnosis
        The verdict, the named effects with their parameters and uncertainties, the fit
        quality, the signatures, and ``fitted_scenario`` (a Scenario with the found effects on).

    Raises
    ------
    BadValueError
        A recording the diagnosis cannot use; an option that does not apply
        (``fit_intensity`` without ``truthless``, ``reference_V`` without ``invert``).
    KeyboardInterrupt
        Ctrl-C: the diagnosis stops at its next stage.
    """
    _not_applying(not truthless, "applies only with truthless=True",
                  fit_intensity=fit_intensity is True)
    rec, channels_text, expression = _recording(recording, channels=channels, where=where)
    out = _call(
        _core.diagnose, _scenario(scenario), rec,
        _bool(truthless, "truthless"), _bool(fit_intensity, "fit_intensity"),
        _strings(effects, "effects"), _float(noise, "noise"), _int(max_effects, "max_effects"),
        _float(significance, "significance"), channels_text,
        _bool(invert, "invert"), _reference(invert, reference_V),
        _rows(expression, split, average_repeats),
        "" if report is None else os.fspath(report), _threads(threads))
    return Diagnosis(out["report"], out["fitted_toml"], out["markdown"])
