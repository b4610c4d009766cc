"""quadsun's exceptions by kind and the argument checks whose messages name the Python parameter."""

from __future__ import annotations

import errno
import numbers
import os
import re
from typing import Any, Mapping, Sequence

import numpy as np

from . import _quadsun as _core

__all__ = ["Error", "BadValueError", "BadTypeError", "BadKeyError", "MissingFileError"]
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
    nearest : list of str
        For an unknown key, the known keys nearest to it (also named in the message).
    """

    file: str | None = None
    line: int | None = None
    key: str | None = None
    nearest: list[str] = []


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
_NEAREST = re.compile(r"\(nearest: ([^)]*)\)")


def _python_names(message: str) -> str:
    if message.startswith("--set "):  # an override's refusal: "--set key=value: what"
        head, sep, rest = message[len("--set "):].partition(": ")
        if sep:
            return f"sets item {head!r}: " + _python_names(rest)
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
        nearest = _NEAREST.search(message)
        err.nearest = [k.strip().strip("'") for k in nearest.group(1).split(",")] if nearest else []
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


_CHANNELS = ("A", "B", "C", "D")
_SUN_COLUMNS = ("sun_x", "sun_y", "sun_z")


def _channel_map(channels: Any) -> dict[str, str]:
    """``channels`` as {channel: column}: a dict ``{"A": "V4", ...}`` or the command line's
    ``"A=V4,B=V2,C=V3,D=V1"``; {} for none."""
    if channels is None or (isinstance(channels, str) and channels == ""):
        return {}
    if isinstance(channels, str):
        out = {}
        for part in channels.split(","):
            k, eq, v = part.partition("=")
            if not eq or not k.strip() or not v.strip():
                raise BadValueError(f"channels: expected 'A=column,B=column,...', got {channels!r}")
            out[k.strip()] = v.strip()
    elif isinstance(channels, Mapping):
        out = dict(channels)
    else:
        raise BadTypeError(f"channels: expected a dict {{'A': column, ...}} or 'A=column,...', "
                           f"got {_type_name(channels)}")
    for k, v in out.items():
        if k not in _CHANNELS:
            raise BadValueError(f"channels: {k!r} is not a channel (A, B, C, D)")
        if not isinstance(v, str) or not v:
            raise BadTypeError(f"channels[{k!r}]: expected a column name (str), got "
                               f"{_type_name(v)}")
    if sorted(out) != list(_CHANNELS):
        raise BadValueError(f"channels: give all four channels A, B, C, D once, got "
                            f"{', '.join(out)}")
    return out


def _columns_of(value: Any, name: str) -> dict[str, np.ndarray] | None:
    """A mapping or a DataFrame as {column: array}; None for anything else."""
    if isinstance(value, Mapping):
        items = value.items()
    elif hasattr(value, "columns") and hasattr(value, "to_numpy") and hasattr(value, "__getitem__"):
        items = ((c, value[c].to_numpy()) for c in value.columns)  # a pandas DataFrame
    else:
        return None
    out = {}
    for k, v in items:
        if not isinstance(k, str):
            raise BadTypeError(f"{name}: column names must be str, got {_type_name(k)}")
        out[k] = _numbers(v, f"{name}[{k!r}]")
    return out


def _mask(where: Any) -> np.ndarray | None:
    """``where`` as a boolean mask, or None when it is an expression (a str) or not given."""
    if where is None or isinstance(where, str):
        return None
    a = np.asarray(where)
    if a.dtype != bool or a.ndim != 1:
        raise BadTypeError(f"where: expected an expression (str) or a 1-D boolean mask, got "
                           f"{_type_name(where)}" + (f" of dtype {a.dtype}, shape {a.shape}"
                                                      if isinstance(where, np.ndarray) else ""))
    return a


def _recording(value: Any, name: str = "recording", *, channels: Any = None,
               where: Any = None) -> tuple[Any, str, str]:
    """(what the core reads, its channels option, its where expression) for a recording given as
    a path, a mapping of arrays or a DataFrame.

    In memory the columns may be the result arrays (``signals`` (n, 4) [V], ``sun`` (n, 3)) or the
    file's own (``A``..``D``, ``sun_x``..``sun_z``, ``t``, ``temp_C`` ...); ``channels`` picks
    A..D from other columns; a boolean ``where`` keeps the rows where it is True."""
    cmap = _channel_map(channels)
    mask = _mask(where)
    expression = where if isinstance(where, str) else ""
    if _is_path(value):
        if mask is not None:
            raise BadValueError(
                "where: a boolean mask needs the recording in memory (a mapping or DataFrame); "
                "for a file give the expression, e.g. 'abs(alpha_x_deg) <= 20'")
        return _path(value, name), ",".join(f"{k}={v}" for k, v in cmap.items()), expression
    columns = _columns_of(value, name)
    if columns is None:
        raise BadTypeError(
            f"{name}: expected a path, a mapping of arrays (signals, sun, t ...) or a DataFrame, "
            f"got {_type_name(value)}")
    if cmap:
        missing = [c for c in cmap.values() if c not in columns]
        if missing:
            raise BadValueError(f"channels: no column {missing[0]!r} in {name} (columns: "
                                f"{', '.join(columns)})")
        if "signals" in columns:
            raise BadValueError(f"channels: {name} has 'signals' already; channels picks A..D "
                                "from columns of their own")
        columns["signals"] = np.stack([columns.pop(cmap[c]) for c in _CHANNELS], axis=1)
    elif "signals" not in columns and all(c in columns for c in _CHANNELS):
        columns["signals"] = np.stack([columns.pop(c) for c in _CHANNELS], axis=1)
    if "sun" not in columns and all(c in columns for c in _SUN_COLUMNS):
        columns["sun"] = np.stack([columns.pop(c) for c in _SUN_COLUMNS], axis=1)
    if "signals" not in columns:
        raise BadValueError(f"{name}: no signals: give 'signals' (n, 4), columns A, B, C, D, or "
                            f"channels naming four columns (columns: {', '.join(columns)})")
    if mask is not None:
        n = len(columns["signals"])
        if len(mask) != n:
            raise BadValueError(f"where: the mask has {len(mask)} values for {n} samples")
        columns = {k: (v[mask] if v.ndim >= 1 and len(v) == n else v) for k, v in columns.items()}
    return columns, "", expression


def _rows(where: Any, split: Any, average_repeats: Any):
    return _core.Rows(_str(where, "where"), _str(split, "split"), _bool(average_repeats,
                                                                        "average_repeats"))


