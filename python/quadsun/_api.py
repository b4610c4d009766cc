"""The Python API of quadsun over its compiled core ``quadsun._quadsun``.

Every call here is the library call the ``quadsun`` command line makes (python/quadsun_module.cpp
binds them positionally); this layer gives them Python signatures (``inspect.signature`` sees
them), numpydoc docstrings with units, argument checks whose messages name the Python parameter,
exceptions by kind, and result types that keep their units and axes. docs/python.md is the tour.
"""

from __future__ import annotations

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
    "Results",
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

# ---------------------------------------------------------------------------------------------
# Exceptions by kind. Each is a quadsun.Error and the builtin a Python caller expects.


class Error(Exception):
    """Any bad input quadsun refuses: one line naming the problem (file, line, key, row, column).

    Catch it to handle every refusal; catch the builtin (``ValueError``, ``TypeError``,
    ``KeyError``, ``FileNotFoundError``) to handle one kind, as with any numpy or scipy call.

    Attributes
    ----------
    file : str or None
        The file (or text name) the refusal is about, when it is about one.
    line : int or None
        Its 1-based line, when known.
    key : str or None
        The scenario key (``"sensor.height_mm"``) or the Python parameter it is about.
    """

    file: str | None = None
    line: int | None = None
    key: str | None = None


class BadValueError(Error, ValueError):
    """A value quadsun refuses: out of range, not finite, inconsistent with another argument."""


class BadTypeError(Error, TypeError):
    """An argument of a type quadsun cannot use (e.g. a string where numbers are needed)."""


class BadKeyError(Error, KeyError):
    """A scenario key that does not exist (``Scenario.get``)."""

    def __str__(self) -> str:  # KeyError would quote the message
        return str(self.args[0]) if self.args else ""


class MissingFileError(Error, FileNotFoundError):
    """A file argument that does not exist."""


# The command line's option names in the core's messages, as the Python parameters are named.
_PARAMETER_OF_OPTION = {
    "--reference-V": "reference_V",
    "--average-repeats": "average_repeats",
    "--compensate-saturation": "compensate_saturation",
    "--saturation-level": "saturation_level",
    "--gap-aware-sum": "gap_aware_sum",
    "--order-2d": "order_2d",
    "--k-G": "k_G",
    "--k": "k",
    "--order": "order",
    "--where": "where",
    "--split": "split",
    "--invert": "invert",
    "--channels": "channels",
    "--radius": "radius",
    "--threshold": "threshold",
    "--algorithm": "algorithm",
    "--set": "sets",
    "--truthless": "truthless",
    "--noise": "noise",
    "--effects": "effects",
    "--fit-intensity": "fit_intensity",
    "--max-effects": "max_effects",
    "--significance": "significance",
    "--recording": "recording",
    "--calibration": "calibration",
    "--threads": "threads",
}
_OPTION = re.compile(r"--[A-Za-z][A-Za-z0-9-]*")


def _python_names(message: str) -> str:
    return _OPTION.sub(lambda m: _PARAMETER_OF_OPTION.get(m.group(0), m.group(0)), message)


def _call(fn, *args):
    """Calls the core, its refusals raised as the kind of error they are: the class from the
    refusal's ``kind``, its ``file``, ``line`` and ``key`` (the Python parameter for an option)
    kept as attributes."""
    try:
        return fn(*args)
    except _core.Error as e:
        kind = getattr(e, "kind", "bad_value")
        message = _python_names(str(e))
        if kind == "missing_file":
            err = MissingFileError(errno.ENOENT, message)
        else:
            err = {"bad_type": BadTypeError, "unknown_key": BadKeyError}.get(
                kind, BadValueError)(message)
        key = getattr(e, "key", "")
        err.file = getattr(e, "file", "") or None
        err.line = getattr(e, "line", 0) or None
        err.key = _PARAMETER_OF_OPTION.get(key, key) or None
        raise err from None


# ---------------------------------------------------------------------------------------------
# Argument checks: the message names the Python parameter.


def _type_name(value: Any) -> str:
    return type(value).__module__.replace("builtins", "") + (
        "." if type(value).__module__ != "builtins" else ""
    ) + type(value).__qualname__


def _path(value: Any, name: str) -> str:
    try:
        p = os.fspath(value)
    except TypeError:
        raise BadTypeError(f"{name}: expected a path (str or os.PathLike), got {_type_name(value)}")
    if not isinstance(p, str):
        raise BadTypeError(f"{name}: expected a path of str, got {_type_name(p)}")
    if not os.path.exists(p):
        raise MissingFileError(errno.ENOENT, f"{name}: {p}: no such file")
    return p


def _is_path(value: Any) -> bool:
    return isinstance(value, (str, os.PathLike))


def _float(value: Any, name: str) -> float:
    if isinstance(value, (bool, np.bool_)) or not isinstance(value, numbers.Real):
        raise BadTypeError(f"{name}: expected a number, got {_type_name(value)}")
    return float(value)


def _int(value: Any, name: str) -> int:
    if isinstance(value, (bool, np.bool_)) or not isinstance(value, numbers.Integral):
        raise BadTypeError(f"{name}: expected an integer, got {_type_name(value)}")
    return int(value)


def _bool(value: Any, name: str) -> bool:
    if not isinstance(value, (bool, np.bool_)):
        raise BadTypeError(f"{name}: expected True or False, got {_type_name(value)}")
    return bool(value)


def _str(value: Any, name: str) -> str:
    if not isinstance(value, str):
        raise BadTypeError(f"{name}: expected a str, got {_type_name(value)}")
    return value


def _strings(value: Any, name: str) -> list[str]:
    if isinstance(value, str) or not isinstance(value, (Sequence, np.ndarray)):
        raise BadTypeError(f"{name}: expected a sequence of str, got {_type_name(value)}")
    out = list(value)
    for v in out:
        if not isinstance(v, str):
            raise BadTypeError(f"{name}: expected a sequence of str, got an item {_type_name(v)}")
    return out


def _numbers(value: Any, name: str) -> np.ndarray:
    try:
        a = np.asarray(value, dtype=np.float64)
    except (TypeError, ValueError):
        raise BadTypeError(f"{name}: expected numbers (array_like), got {_type_name(value)}")
    return a


def _threads(value: Any) -> int:
    t = _int(value, "threads")
    if t < 0:
        raise BadValueError(f"threads: must be >= 0 (0: OpenMP's default), got {t}")
    return t


def _recording(value: Any, name: str = "recording") -> Any:
    """A path, or a mapping of arrays (``signals`` (n, 4) [V], ``sun`` (n, 3), ``t`` [s] ...)."""
    if _is_path(value):
        return _path(value, name)
    if isinstance(value, Mapping):
        out = {}
        for k, v in value.items():
            if not isinstance(k, str):
                raise BadTypeError(f"{name}: keys must be str, got {_type_name(k)}")
            if isinstance(v, Mapping) or isinstance(v, str):
                continue  # stats and other non-array members of a result: not columns
            if k in ("calibration", "grid_shape"):
                continue
            out[k] = _numbers(v, f"{name}[{k!r}]")
        return out
    raise BadTypeError(
        f"{name}: expected a path or a mapping of arrays (signals, sun, t ...), "
        f"got {_type_name(value)}"
    )


def _rows(where: Any, split: Any, average_repeats: Any):
    return _core.Rows(_str(where, "where"), _str(split, "split"), _bool(average_repeats,
                                                                        "average_repeats"))


# ---------------------------------------------------------------------------------------------
# Result types.

Status = enum.IntFlag("Status", dict(_core.STATUS_BITS), module=__name__.rsplit(".", 1)[0])
Status.__doc__ = """The forward model's status bits of a point (``status``; models/sensor_model.h).

INVALID_SUN (not a unit vector with sz > 0), SPOT_OFF (no element lit), COARSE (fewer than 3
lit), SATURATED (a channel at U_sat), ADC_CLIPPED (a channel outside [0, FS] before the ADC).
Arrays of bits combine with them as integers: ``out["status"] & quadsun.Status.COARSE``;
``quadsun.Status(int(out["status"][k]))`` names one point's bits.
"""

Flags = enum.IntFlag("Flags", dict(_core.FLAG_BITS), module=__name__.rsplit(".", 1)[0])
Flags.__doc__ = """The flight algorithm's flags of an estimate (``flags``; models/processing/processor.h).

DARK (nothing lit), COARSE (fewer than 3 lit: no fine angle), SATURATED, COMPENSATED (eq. 24-26
applied), COMPENSATION_FAILED (saturated, the compensation's assumptions fail), NOT_CONVERGED.
"""

# Units of every result array, as the HDF5 files of the command line write them.
UNITS: dict[str, str] = {
    "sun": "1",
    "t": "s",
    "temp_C": "degC",
    "alpha_x": "deg",
    "alpha_y": "deg",
    "signals": "V",
    "ideal": "V",
    "counts": "count",
    "areas": "mm^2",
    "spot_centre": "mm",
    "x0": "1",
    "y0": "1",
    "lit": "elements",
    "status": "bits",
    "valid": "1",
    "flags": "bits",
    "error": "deg",
    "estimate_alpha_x": "deg",
    "estimate_alpha_y": "deg",
    "fine": "1",
}

# The trailing axis of a (n, m) result, by name: its dimension and coordinate labels (the HDF5
# datasets' `columns`).
_TRAILING = {
    "sun": ("component", ["sun_x", "sun_y", "sun_z"]),
    "signals": ("channel", ["A", "B", "C", "D"]),
    "ideal": ("channel", ["A", "B", "C", "D"]),
    "counts": ("channel", ["A", "B", "C", "D"]),
    "areas": ("piece", list(PIECES)),
    "spot_centre": ("axis", ["x_D", "y_D"]),
}


class Results(dict):
    """The arrays of a quadsun call, by name, with their units and (for grids) their axes.

    A ``dict`` of ``numpy.ndarray`` (one row per point or sample), so ``out["signals"]`` works as
    before; besides:

    Attributes
    ----------
    units : dict of str
        The unit of each array, as the command line's HDF5 files write them (``"V"``, ``"deg"``,
        ``"mm^2"``, ``"bits"``, ``"1"`` for dimensionless).
    grid_shape : tuple of int or None
        ``(n_alpha_y, n_alpha_x)`` when the points are a rectilinear grid (attitude kind
        ``grid``), else None.

    Notes
    -----
    ``status`` and ``flags`` are bit masks; :class:`Status` and :class:`Flags` name their bits.
    Non-array members (``stats``, ``calibration``) are kept as they are.
    """

    def __init__(self, arrays: Mapping[str, Any], grid_shape: tuple[int, int] | None = None):
        super().__init__(arrays)
        self.grid_shape = tuple(grid_shape) if grid_shape else None
        self.units = {k: UNITS[k] for k in self if k in UNITS}

    def __reduce__(self):
        return (Results, (dict(self), self.grid_shape))

    def grid(self, name: str) -> np.ndarray:
        """The array ``name`` on the grid: shape ``grid_shape + trailing`` (rows alpha_y).

        Parameters
        ----------
        name : str
            A per-point array of these results (``"error"``, ``"signals"`` ...).

        Returns
        -------
        ndarray
            Shape ``(n_alpha_y, n_alpha_x)`` plus the array's trailing axes.

        Raises
        ------
        BadValueError
            When the points are not a grid.
        """
        if not self.grid_shape:
            raise BadValueError(f"{name}: the points are not a grid (no grid_shape)")
        a = np.asarray(self[name])
        return a.reshape(self.grid_shape + a.shape[1:])

    def to_xarray(self):
        """The arrays as an ``xarray.Dataset`` (Debian's python3-xarray).

        On a grid the dimensions are ``alpha_y`` and ``alpha_x`` with the grid's angles [deg] as
        coordinates; otherwise ``sample``, with ``alpha_x`` and ``alpha_y`` as coordinates along
        it. Trailing axes are named as the HDF5 files' ``columns`` (``channel`` A-D, ``piece`` as
        :data:`PIECES`, ``component`` sun_x..sun_z, ``axis`` x_D, y_D); every variable carries its ``units`` attribute; ``stats`` (a dict) is kept as
        the dataset's ``stats`` attribute, JSON text.

        Returns
        -------
        xarray.Dataset

        Raises
        ------
        ImportError
            When xarray is not installed (``apt-get install python3-xarray``).
        """
        try:
            import xarray as xr
        except ImportError as e:
            raise ImportError(
                "Results.to_xarray needs xarray: apt-get install python3-xarray") from e
        import json

        variables, coords = {}, {}
        if self.grid_shape:
            ny, nx = self.grid_shape
            point_dims = ("alpha_y", "alpha_x")
            coords["alpha_x"] = ("alpha_x", self.grid("alpha_x")[0, :], {"units": "deg"})
            coords["alpha_y"] = ("alpha_y", self.grid("alpha_y")[:, 0], {"units": "deg"})
        else:
            point_dims = ("sample",)
            for c in ("alpha_x", "alpha_y"):
                if c in self:
                    coords[c] = ("sample", np.asarray(self[c]), {"units": "deg"})
        for name, value in self.items():
            if name in ("alpha_x", "alpha_y") or not isinstance(value, np.ndarray):
                continue
            a = self.grid(name) if self.grid_shape else value
            dims = point_dims
            if name in _TRAILING and value.ndim == 2:
                dim, labels = _TRAILING[name]
                dims = point_dims + (dim,)
                coords.setdefault(dim, (dim, labels))
            attrs = {"units": UNITS[name]} if name in UNITS else {}
            variables[name] = (dims, a, attrs)
        ds = xr.Dataset(variables, coords=coords)
        if isinstance(self.get("stats"), Mapping):
            ds.attrs["stats"] = json.dumps(self["stats"])
        return ds


def _results(d: dict) -> Results:
    shape = d.pop("grid_shape", None)
    return Results(d, shape)


# ---------------------------------------------------------------------------------------------
# Scenarios.

_KEY_PART = re.compile(r"^([A-Za-z0-9_]+)(?:\[(\d+)\])?$")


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
            ``"effects.noise.sigma_V"`` [V] (units as :func:`effects` lists them).
        value : bool, int, float, str, or a sequence of them
            numpy scalars (``np.int64``, ``np.float32``, ``np.bool_``) and arrays are taken as
            their Python values.

        Returns
        -------
        Scenario
            This scenario, so that calls chain. A refused value leaves it unchanged.

        Raises
        ------
        BadValueError
            A key the scenario does not have or a value its validator refuses (named).
        BadTypeError
            A value that is not a bool, number, string or sequence of them.
        """
        _str(key, "key")
        if not isinstance(value, (bool, numbers.Number, str, Sequence, np.ndarray, np.generic)):
            raise BadTypeError(
                f"value of {key}: expected a bool, number, string or list, got {_type_name(value)}")
        _call(self._native.set, key, value)
        return self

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
            A key the scenario does not have, naming the keys at the level where it failed.
        """
        node: Any = tomllib.loads(self.to_toml())
        done = []
        for part in _str(key, "key").split("."):
            m = _KEY_PART.match(part)
            name = m.group(1) if m else part
            if not isinstance(node, dict) or name not in node:
                here = ".".join(done) or "the top level"
                have = ", ".join(sorted(node)) if isinstance(node, dict) else "no keys"
                raise BadKeyError(f"{key}: no key '{name}' at {here} (there: {have})")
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
        return _results(_call(self._native.simulate, s, _threads(threads), _bool(areas, "areas")))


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
        channels: str = "",
        invert: bool = False,
        reference_V: float = 0.0,
        where: str = "",
        split: str = "",
        average_repeats: bool = False,
        threads: int = 0,
    ) -> Results:
        """``quadsun process``: the calibration applied to a recording, scored on its truth.

        Parameters
        ----------
        recording : str, os.PathLike or mapping
            A CSV or HDF5 recording, or a mapping of arrays: ``signals`` (n, 4) [V], optionally
            ``sun`` (n, 3), ``t`` [s] and other columns (e.g. :meth:`Scenario.simulate`'s output).
        radius : float, optional
            Off-axis radius [deg] of the second statistics.
        threshold : float, optional
            Accuracy [deg] of the "FOV at accuracy" statistic.
        channels : str, optional
            The file's columns of A..D, e.g. ``"A=V4,B=V2,C=V3,D=V1"``.
        invert, reference_V : bool, float, optional
            Inverted front end: signal = reference_V [V] - raw.
        where : str, optional
            Keep the samples where this muparser expression holds (``"abs(alpha_x_deg) <= 20"``;
            columns in docs/processing.md).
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
        return _results(_call(
            self._native.process_recording, _recording(recording),
            _float(radius, "radius"), _float(threshold, "threshold"), _str(channels, "channels"),
            _bool(invert, "invert"), _float(reference_V, "reference_V"),
            _rows(where, split, average_repeats), _threads(threads)))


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
    order: int = 7,
    order_2d: int = 5,
    compensate_saturation: bool = False,
    gap_aware_sum: bool = False,
    saturation_level: float | None = None,
    k: float | None = None,
    k_G: float | None = None,
    channels: str = "",
    invert: bool = False,
    reference_V: float = 0.0,
    where: str = "",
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
        Odd polynomial order (poly, poly_gap); 2-D polynomial order (poly2d).
    compensate_saturation : bool, optional
        Fit the saturation compensation (eq. 19-26).
    gap_aware_sum : bool, optional
        Compensate with U_max at the estimated position instead of a constant.
    saturation_level : float, optional
        Saturation detection level [V]; default from the data.
    k : float, optional
        Crosstalk coefficient of eq. (18) (with ``compensate_saturation``); default fitted.
    k_G : float, optional
        Gap coefficient (poly_gap); default fitted.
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
        Too few samples, an order the data cannot support, conflicting arguments (reading
        options without ``recording``; ``k`` without ``compensate_saturation``) ...
    """
    reading = {"channels": channels != "", "invert": invert is True, "where": where != "",
               "split": split != "", "average_repeats": average_repeats is True}
    if recording is None and any(reading.values()):
        named = ", ".join(k for k, v in reading.items() if v)
        raise BadValueError(f"{named}: apply to a recording; none given (recording=None "
                            "calibrates on the scenario's simulated attitude set)")
    if k is not None and not compensate_saturation:
        raise BadValueError("k: the crosstalk coefficient is used only with "
                            "compensate_saturation=True")
    rec = None if recording is None else _recording(recording)
    return Calibration(_call(
        _core.calibrate, _scenario(scenario), rec, _str(algorithm, "algorithm"),
        _int(order, "order"), _int(order_2d, "order_2d"),
        _bool(compensate_saturation, "compensate_saturation"), _bool(gap_aware_sum,
                                                                     "gap_aware_sum"),
        0.0 if saturation_level is None else _float(saturation_level, "saturation_level"),
        -1.0 if k is None else _float(k, "k"), -1.0 if k_G is None else _float(k_G, "k_G"),
        _str(channels, "channels"), _bool(invert, "invert"), _float(reference_V, "reference_V"),
        _rows(where, split, average_repeats), _threads(threads)))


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
    out = _results(_call(
        _core.errormap, _scenario(scenario), None if calibration is None else calibration._native,
        _str(algorithm or "poly", "algorithm"), _float(radius, "radius"),
        _float(threshold, "threshold"), _threads(threads)))
    out["calibration"] = Calibration(out["calibration"])
    return out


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
    channels: str = "",
    invert: bool = False,
    reference_V: float = 0.0,
    where: str = "",
    split: str = "",
    average_repeats: bool = False,
    report: str | os.PathLike[str] | None = None,
    threads: int = 0,
) -> dict[str, Any]:
    """``quadsun diagnose``: where a recording and the model disagree, and which physics explains it.

    Parameters
    ----------
    scenario : Scenario
        The nominal model (what the user believes the sensor is).
    recording : str, os.PathLike or mapping
        The recording: a file, or a mapping with ``signals`` (n, 4) [V], ``sun`` (n, 3) (the
        truth; not needed with ``truthless``), ``t`` [s], ``temp_C`` ...
    truthless : bool, optional
        Telemetry without attitude: each sample's direction is fitted.
    fit_intensity : bool, optional
        Truthless: also a per-sample signal scale.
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
    dict
        report.json's content: the verdict, the named effects with their parameters and
        uncertainties, the fit quality, the signatures ...

    Raises
    ------
    KeyboardInterrupt
        Ctrl-C: the diagnosis stops at its next stage.
    """
    return _call(
        _core.diagnose, _scenario(scenario), _recording(recording),
        _bool(truthless, "truthless"), _bool(fit_intensity, "fit_intensity"),
        _strings(effects, "effects"), _float(noise, "noise"), _int(max_effects, "max_effects"),
        _float(significance, "significance"), _str(channels, "channels"),
        _bool(invert, "invert"), _float(reference_V, "reference_V"),
        _rows(where, split, average_repeats),
        "" if report is None else os.fspath(report), _threads(threads))
