"""quadsun's result types: :class:`Results` (the arrays of a call, with their units, axes and
statistics; HDF5 in the command line's format), :class:`Diagnosis` (typed fields over report.json,
the fitted scenario), and the bit names :class:`Status` and :class:`Flags`."""

from __future__ import annotations

import dataclasses
import enum
import json
import os
from pathlib import Path
from typing import Any, Mapping

import numpy as np

from . import _quadsun as _core
from ._errors import BadTypeError, BadValueError, MissingFileError, _path, _type_name

__all__ = ["Status", "Flags", "UNITS", "Results", "Diagnosis", "FitQuality", "Effect",
           "Rejected", "Signature", "Region"]


def _bits_of(cls, values):
    """The members of this flag type for each element of ``values``.

    Parameters
    ----------
    values : int or array_like of int
        Bit masks (``out.status``, ``out.flags``).

    Returns
    -------
    ndarray of object, or one member
        Same shape as ``values``: each element its flag value, which names its bits
        (``str(v)``, ``v.name``, ``Flags.COARSE in v``).
    """
    a = np.asarray(values)
    if a.dtype.kind not in "iub":
        raise BadTypeError(f"{cls.__name__}.of: expected integer bit masks, got dtype {a.dtype}")
    if a.ndim == 0:
        return cls(int(a))
    out = np.empty(a.shape, dtype=object)
    for i, v in np.ndenumerate(a):
        out[i] = cls(int(v))
    return out


Status = enum.IntFlag("Status", dict(_core.STATUS_BITS), module="quadsun")
Status.__doc__ = """The forward model's status bits of a point (``status``; models/sensor_model.h).

INVALID_SUN (not a unit vector with sz > 0), SPOT_OFF (no element lit), COARSE (fewer than 3
lit), SATURATED (a channel at U_sat), ADC_CLIPPED (a channel outside [0, FS] before the ADC).
Arrays of bits combine with them as integers: ``out.status & quadsun.Status.COARSE``;
``quadsun.Status.of(out.status)`` names every point's bits (an array of Status).
"""
Status.of = classmethod(_bits_of)

Flags = enum.IntFlag("Flags", dict(_core.FLAG_BITS), module="quadsun")
Flags.__doc__ = """The flight algorithm's flags of an estimate (``flags``; models/processing/processor.h).

DARK (nothing lit), COARSE (fewer than 3 lit: no fine angle), SATURATED, COMPENSATED (eq. 24-26
applied), COMPENSATION_FAILED (saturated, the compensation's assumptions fail), NOT_CONVERGED.
``quadsun.Flags.of(out.flags)`` names every estimate's flags (an array of Flags).
"""
Flags.of = classmethod(_bits_of)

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

# CF long names (to_xarray).
_LONG_NAME = {
    "sun": "sun unit vector in the sensor frame",
    "t": "time",
    "temp_C": "detector temperature",
    "alpha_x": "sun angle about the sensor's y axis, atan(sx / sz)",
    "alpha_y": "sun angle about the sensor's x axis, atan(sy / sz)",
    "signals": "channel voltages (noise and ADC as switched)",
    "ideal": "channel voltages without noise and ADC",
    "counts": "ADC counts",
    "areas": "lit area of each piece of the detector",
    "spot_centre": "spot centre in the detector frame",
    "x0": "ratio x0 = ((B+C)-(A+D))/sum (eq. 1)",
    "y0": "ratio y0 = ((A+B)-(C+D))/sum (eq. 2)",
    "lit": "number of lit elements",
    "status": "forward model status bits",
    "valid": "an angle was estimated",
    "flags": "flight algorithm flags",
    "error": "angle between the estimated and the true sun vector",
    "estimate_alpha_x": "estimated alpha_x",
    "estimate_alpha_y": "estimated alpha_y",
    "fine": "inside the fine field of view",
    "theta": "off-axis angle",
    "phi": "azimuth of the off-axis direction",
    "rotation": "turntable rotation",
    "sample": "sample index",
}

_BITS = {"status": Status, "flags": Flags}

# The trailing axis of a (n, m) result, by name: its dimension and coordinate labels (the HDF5
# datasets' `columns`).
_TRAILING = {
    "sun": ("component", ["sun_x", "sun_y", "sun_z"]),
    "signals": ("channel", ["A", "B", "C", "D"]),
    "ideal": ("channel", ["A", "B", "C", "D"]),
    "counts": ("channel", ["A", "B", "C", "D"]),
    "areas": ("piece", list(_core.PIECES)),
    "spot_centre": ("axis", ["x_D", "y_D"]),
}

# The slow axis of a two-axis set, as the files name it.
_SLOW_AXES = ("alpha_y_deg", "theta_deg")

# Non-array datasets of the command line's files, and what Results keeps them as.
_TEXT_DATASETS = ("config_toml", "calibration_toml", "stats_json")


class Results(dict):
    """The arrays of a quadsun call, by name, with their units, axes and statistics.

    A ``dict`` of ``numpy.ndarray`` only (one row per point or sample), so
    ``{k: v.shape for k, v in r.items()}`` and ``np.savez(f, **r)`` work; each array is also an
    attribute (``r.signals`` is ``r["signals"]``). ``copy()`` and ``|`` keep the type and the
    attributes below.

    Attributes
    ----------
    units : dict of str
        The unit of each array, as the command line's HDF5 files write them (``"V"``, ``"deg"``,
        ``"mm^2"``, ``"bits"``, ``"1"`` for dimensionless).
    grid_shape : tuple of int or None
        ``(n_slow, n_fast)`` when the points are a rectilinear set (a grid: alpha_y, alpha_x; a
        cone: theta, phi), else None.
    axes : dict of str to ndarray
        The set's axes [deg] by dimension, slow axis first (``{"alpha_y": ..., "alpha_x": ...}``,
        ``{"theta": ..., "phi": ...}``, ``{"rotation": ...}``); empty for other sets. Exactly the
        values the set was made of.
    stats : dict or None
        The command's JSON statistics (errormap, process_recording).
    calibration : Calibration or None
        The calibration an error map used.
    time_series : bool
        The points are samples in time (``t`` increasing): to_xarray indexes them by ``t``.
    scenario_toml : str or None
        The resolved scenario of a simulation or map (the files' ``config_toml``).

    Notes
    -----
    ``status`` and ``flags`` are bit masks; :class:`Status` and :class:`Flags` name their bits.
    """

    def __init__(self, arrays: Mapping[str, Any] = (), *, grid_shape=None, axes=None,
                 stats=None, calibration=None, time_series=False, scenario_toml=None):
        super().__init__(arrays)
        for k, v in self.items():
            if not isinstance(v, np.ndarray):
                raise BadTypeError(f"Results[{k!r}]: expected a numpy array, got {_type_name(v)}")
        self.grid_shape = tuple(int(n) for n in grid_shape) if grid_shape else None
        self.axes = {str(k): np.asarray(v) for k, v in dict(axes or {}).items()}
        self.stats = stats
        self.calibration = calibration
        self.time_series = bool(time_series)
        self.scenario_toml = scenario_toml

    def _attrs(self) -> dict:
        return {"grid_shape": self.grid_shape, "axes": self.axes, "stats": self.stats,
                "calibration": self.calibration, "time_series": self.time_series,
                "scenario_toml": self.scenario_toml}

    @property
    def units(self) -> dict[str, str]:
        """The unit of each array (``""`` for one quadsun does not name)."""
        return {k: UNITS.get(k, "") for k in self}

    def __getattr__(self, name: str) -> np.ndarray:
        if name.startswith("__"):
            raise AttributeError(name)
        try:
            return self[name]
        except KeyError:
            raise AttributeError(f"Results has no array or attribute {name!r} (arrays: "
                                 f"{', '.join(self) or 'none'})") from None

    def __dir__(self):
        return sorted(set(super().__dir__()) | set(self))

    def __missing__(self, key):
        if key in ("stats", "calibration", "grid_shape", "units", "axes"):
            raise KeyError(f"{key!r} is an attribute of the results, not an array: "
                           f"results.{key}")
        raise KeyError(key)

    def copy(self) -> "Results":
        """A shallow copy that keeps the type and the attributes (the arrays are shared)."""
        return Results(dict(self), **self._attrs())

    def __or__(self, other):
        if not isinstance(other, Mapping):
            return NotImplemented
        return Results({**self, **other}, **self._attrs())

    def __ror__(self, other):
        if not isinstance(other, Mapping):
            return NotImplemented
        return Results({**other, **self}, **self._attrs())

    def __reduce__(self):
        return (_results_from_state, (dict(self), self._attrs()))

    def __repr__(self) -> str:
        n = len(next(iter(self.values()))) if self else 0
        layout = ""
        if self.grid_shape and self.axes:
            layout = ", " + " x ".join(f"{k} {len(v)}" for k, v in self.axes.items())
        elif self.time_series:
            layout = ", in time"
        extras = [a for a in ("stats", "calibration") if getattr(self, a) is not None]
        return (f"<quadsun.Results {n} points{layout}: {', '.join(self)}"
                + (f"; {', '.join(extras)}" if extras else "") + ">")

    def grid(self, name: str) -> np.ndarray:
        """The array ``name`` on the grid: shape ``grid_shape + trailing`` (rows: the slow axis).

        Parameters
        ----------
        name : str
            A per-point array of these results (``"error"``, ``"signals"`` ...).

        Returns
        -------
        ndarray
            Shape ``grid_shape`` plus the array's trailing axes.

        Raises
        ------
        BadValueError
            When the points are not a grid.
        """
        if not self.grid_shape:
            raise BadValueError(f"{name}: the points are not a grid (no grid_shape)")
        a = np.asarray(self[name])
        return a.reshape(self.grid_shape + a.shape[1:])

    def to_dataframe(self):
        """The arrays as a ``pandas.DataFrame``, one row per point, (n, m) arrays as columns.

        Returns
        -------
        pandas.DataFrame
            Columns named as the command line's CSV files: ``sun_x``, ``sun_y``, ``sun_z``,
            ``A`` .. ``D`` (signals), ``ideal_A`` .., ``areas_A`` .., ``spot_centre_x_D`` ...

        Raises
        ------
        ImportError
            Without pandas (``apt-get install python3-pandas``).
        """
        import pandas as pd

        columns = {}
        for name, a in self.items():
            if a.ndim == 1:
                columns[name] = a
                continue
            labels = _TRAILING.get(name, (None, [str(j) for j in range(a.shape[1])]))[1]
            for j, label in enumerate(labels):
                if name == "sun" or name == "signals":
                    columns[label] = a[:, j]
                else:
                    columns[f"{name}_{label}"] = a[:, j]
        return pd.DataFrame(columns)

    def to_xarray(self):
        """The arrays as an ``xarray.Dataset`` with CF attributes (Debian's python3-xarray).

        On a grid the dimensions are the set's axes with their exact values as coordinates
        (``alpha_y``, ``alpha_x`` [deg]; a cone's ``theta``, ``phi``), so ``sel(alpha_x=-14.5)``
        works; a time series is indexed by ``t`` [s]; other points by ``sample``. The per-point
        angles of a non-grid set are coordinates along its dimension. Trailing axes are named as
        the HDF5 files' ``columns`` (``channel`` A-D, ``piece``, ``component``, ``axis``). Every
        variable carries ``units`` and ``long_name``; ``status`` and ``flags`` carry
        ``flag_masks`` and ``flag_meanings``; ``stats`` is the dataset's ``stats`` attribute
        (JSON text).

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

        def attrs(name):
            a = {}
            if name in UNITS or name in ("theta", "phi", "rotation"):
                a["units"] = UNITS.get(name, "deg")
            if name in _LONG_NAME:
                a["long_name"] = _LONG_NAME[name]
            if name in _BITS:
                bits = list(_BITS[name])
                a["flag_masks"] = np.array([int(b) for b in bits], dtype=np.uint32)
                a["flag_meanings"] = " ".join(b.name for b in bits)
                a.pop("units", None)  # CF: flags have no units
            return a

        variables, coords = {}, {}
        on_axes = bool(self.grid_shape and self.axes and len(self.axes) == len(self.grid_shape))
        if on_axes:
            point_dims = tuple(self.axes)
            for dim, values in self.axes.items():
                coords[dim] = (dim, values, attrs(dim))
        elif self.time_series and "t" in self:
            point_dims = ("t",)
            coords["t"] = ("t", self["t"], attrs("t"))
        else:
            point_dims = ("sample",)
        for name, value in self.items():
            if name == "t" and "t" in coords:
                continue
            a = self.grid(name) if on_axes else value
            if on_axes and name in self.axes:
                continue
            dims = point_dims
            if name in _TRAILING and value.ndim == 2:
                dim, labels = _TRAILING[name]
                dims = point_dims + (dim,)
                coords.setdefault(dim, (dim, labels))
            if not on_axes and name in ("alpha_x", "alpha_y"):
                coords[name] = (dims, a, attrs(name))
                continue
            variables[name] = (dims, a, attrs(name))
        ds = xr.Dataset(variables, coords=coords)
        if isinstance(self.stats, Mapping):
            ds.attrs["stats"] = json.dumps(self.stats)
        ds.attrs["Conventions"] = "CF-1.8"
        return ds

    def save(self, path: str | os.PathLike[str]) -> None:
        """Write the results as an HDF5 file in the command line's format (h5py).

        Each array a dataset with its ``units`` (and ``columns`` for (n, m) arrays), the set's
        axes under ``axes/<name>_deg``, the root attribute ``grid_shape``, ``stats_json``,
        ``calibration_toml``, ``config_toml`` when known, and ``complete = 1``; written to
        ``path + ".tmp"`` and renamed when complete, as the command line does. ``quadsun``
        commands read it as a recording (``--recording``), :meth:`load` reads it back.

        Parameters
        ----------
        path : str or os.PathLike
            The file to write.
        """
        import h5py

        from . import __version__

        target = os.fspath(path)
        tmp = target + ".tmp"
        strings = h5py.string_dtype()
        try:
            with h5py.File(tmp, "w", track_order=True) as f:
                for name, a in self.items():
                    ds = f.create_dataset(name, data=a.astype(np.uint8) if a.dtype == bool else a)
                    ds.attrs.create("units", UNITS.get(name, ""), dtype=strings)
                    if a.ndim == 2:
                        labels = _TRAILING.get(name, (None, [str(j) for j in range(a.shape[1])]))[1]
                        ds.attrs.create("columns", ",".join(labels), dtype=strings)
                if self.axes:
                    g = f.create_group("axes")
                    for dim, values in self.axes.items():
                        ds = g.create_dataset(f"{dim}_deg", data=np.asarray(values, np.float64))
                        ds.attrs.create("units", "deg", dtype=strings)
                if self.grid_shape:
                    f.attrs["grid_shape"] = np.asarray(self.grid_shape, dtype=np.int32)
                if self.stats is not None:
                    f.create_dataset("stats_json", data=json.dumps(self.stats), dtype=strings)
                if self.calibration is not None:
                    f.create_dataset("calibration_toml", data=self.calibration.to_toml(),
                                     dtype=strings)
                if self.scenario_toml:
                    f.create_dataset("config_toml", data=self.scenario_toml, dtype=strings)
                f.attrs.create("quadsun_version", __version__, dtype=strings)
                f.attrs["time_series"] = np.int32(self.time_series)
                f.attrs["complete"] = np.int32(1)
            os.replace(tmp, target)
        except BaseException:
            if os.path.exists(tmp):
                os.remove(tmp)
            raise

    @classmethod
    def load(cls, path: str | os.PathLike[str]) -> "Results":
        """Read a results file: one :meth:`save` wrote, or ``quadsun simulate``/``errormap``'s.

        Parameters
        ----------
        path : str or os.PathLike
            An HDF5 file of the command line's layout.

        Returns
        -------
        Results
            Its per-point datasets as arrays (``fine`` and ``valid`` as bool), the axes,
            ``grid_shape``, ``stats`` (from ``stats_json``), ``calibration`` (from
            ``calibration_toml``) and ``scenario_toml``.

        Raises
        ------
        MissingFileError
            When ``path`` does not exist.
        BadValueError
            Not an HDF5 file, or one left incomplete (no ``complete`` attribute).
        """
        import h5py

        from ._api import Calibration

        p = _path(path, "path")
        try:
            f = h5py.File(p, "r")
        except OSError as e:
            raise BadValueError(f"{p}: not an HDF5 file ({e})") from None
        with f:
            if int(f.attrs.get("complete", 0)) != 1:
                raise BadValueError(f"{p}: incomplete (no root attribute complete = 1)")
            arrays = {}
            for name, ds in f.items():
                if not isinstance(ds, h5py.Dataset) or name in _TEXT_DATASETS or ds.ndim == 0:
                    continue
                a = ds[()]
                if name in ("fine", "valid"):
                    a = a.astype(bool)
                arrays[name] = a

            def text(name):
                if name not in f:
                    return None
                v = f[name][()]
                return v.decode() if isinstance(v, bytes) else str(v)

            axes = {}
            if "axes" in f:
                # Slow axis first, as grid_shape (n_axis1, n_axis0): alpha_y before alpha_x,
                # theta before phi (HDF5 lists a group's members alphabetically).
                names = sorted(f["axes"], key=lambda n: n not in _SLOW_AXES)
                for n in names:
                    axes[n[:-4] if n.endswith("_deg") else n] = f["axes"][n][()]
            stats = text("stats_json")
            cal = text("calibration_toml")
            return cls(
                arrays,
                grid_shape=tuple(int(n) for n in f.attrs["grid_shape"])
                if "grid_shape" in f.attrs else None,
                axes=axes, stats=None if stats is None else json.loads(stats),
                calibration=None if cal is None else Calibration.from_toml(cal, p),
                time_series=bool(f.attrs.get("time_series", 0)),
                scenario_toml=text("config_toml"))


def _results_from_state(arrays: dict, attrs: dict) -> Results:
    return Results(arrays, **attrs)


def _results(d: dict, scenario_toml: str | None = None) -> Results:
    """Results from the core's dict: its arrays, and its grid axes and statistics as attributes."""
    axes = dict(d.pop("axes", []) or [])
    time_series = bool(d.pop("time_series", False))
    stats = d.pop("stats", None)
    calibration = d.pop("calibration", None)
    if calibration is not None:
        from ._api import Calibration

        calibration = Calibration(calibration)
    shape = tuple(len(v) for v in axes.values()) if len(axes) == 2 else None
    return Results(d, grid_shape=shape, axes=axes, stats=stats, calibration=calibration,
                   time_series=time_series, scenario_toml=scenario_toml)


# ---------------------------------------------------------------------------------------------
# The diagnosis result: typed fields over report.json.


def _fields(cls, d: Mapping[str, Any], **renamed) -> dict:
    """The keyword arguments of dataclass ``cls`` from ``d`` (``renamed``: field -> key)."""
    out = {}
    for f in dataclasses.fields(cls):
        key = renamed.get(f.name, f.name)
        if key in d:
            out[f.name] = d[key]
    return out


@dataclasses.dataclass(frozen=True)
class FitQuality:
    """How well a model fits the recording.

    Attributes
    ----------
    chi2_dof : float
        Chi-squared per degree of freedom with the noise sigma (1: fits to the noise).
    rms_V : float
        Residual RMS [V] per channel.
    bic : float
        Bayesian information criterion of the fit.
    n_params : int
        Fitted parameters (G and the effects').
    G_V : float
        The fitted signal scale G [V] (eq. 3's G: full-element signal at normal incidence).
    G_V_sigma : float
        Its standard uncertainty [V].
    """

    chi2_dof: float = float("nan")
    rms_V: float = float("nan")
    bic: float = float("nan")
    n_params: int = 0
    G_V: float = float("nan")
    G_V_sigma: float = float("nan")


@dataclasses.dataclass(frozen=True)
class Effect:
    """A library effect the diagnosis named, with its fitted parameters.

    Attributes
    ----------
    name : str
        The effect switch (``effects.<name>`` in a scenario).
    parameters : dict
        Fitted values by scenario key (units as :func:`quadsun.effects` lists them).
    uncertainties : dict
        Their standard uncertainties.
    delta_bic : float
        The BIC gained by adding it.
    mismatch_removed : float
        The share of the nominal model's excess chi-squared it removes.
    chi2_dof_after, rms_after_V : float
        The fit with it.
    explanation : str
        The physics, in words.
    setting : str
        A fixed switch setting found (e.g. a channel permutation), else "".
    ambiguous_with : list of str
        Effects that explain the recording as well.
    model_spread : dict
        The spread of its parameters over the final selection's fits.
    profiled : list of str
        Without attitude: the parameters whose uncertainty is where the profiled chi-squared rises
        by 1 (the sun directions absorb most of their effect), not the fit's curvature.
    described_gain : float
        Found beside the description of what the library leaves: how much the described score
        (held-out chi-squared plus ln M per parameter) fell with it; 0 for an effect the selection
        named.
    """

    name: str
    parameters: dict = dataclasses.field(default_factory=dict)
    uncertainties: dict = dataclasses.field(default_factory=dict)
    delta_bic: float = float("nan")
    mismatch_removed: float = float("nan")
    chi2_dof_after: float = float("nan")
    rms_after_V: float = float("nan")
    explanation: str = ""
    setting: str = ""
    ambiguous_with: list = dataclasses.field(default_factory=list)
    model_spread: dict = dataclasses.field(default_factory=dict)
    profiled: list = dataclasses.field(default_factory=list)
    described_gain: float = 0.0


@dataclasses.dataclass(frozen=True)
class Rejected:
    """A library candidate the diagnosis tried and did not name.

    Attributes
    ----------
    name : str
        The effect switch.
    reason : str
        Why it was not named.
    delta_bic, mismatch_removed : float
        What it would have gained.
    preferred : bool
        Another effect explains the same better.
    parameters : dict
        Its fitted values.
    """

    name: str
    reason: str = ""
    delta_bic: float = float("nan")
    mismatch_removed: float = float("nan")
    preferred: bool = False
    parameters: dict = dataclasses.field(default_factory=dict)


@dataclasses.dataclass(frozen=True)
class Signature:
    """What the library does not explain, modelled from the data (a smooth function of one
    variable on some channels), validated on held-out samples.

    Attributes
    ----------
    variable : str
        What it is a function of (``direction``, ``time``, ``level``, ``temperature`` ...).
    channels : list of str
        The channels it acts on.
    form : str
        ``additive`` or ``multiplicative``.
    common : bool
        One function for all its channels.
    text : str
        The description, in words.
    held_out_removed : float
        The share of the excess chi-squared it removes on held-out samples.
    chi2_dof_held_out_before, chi2_dof_held_out_after : float
        Held-out fit without and with it.
    size_V : float
        Its RMS size [V].
    channel_size_V : dict
        Its size per channel [V].
    parameters : int
        Its coefficients.
    source : str
        The model it was found on.
    """

    variable: str
    channels: list = dataclasses.field(default_factory=list)
    form: str = ""
    common: bool = False
    text: str = ""
    held_out_removed: float = float("nan")
    chi2_dof_held_out_before: float = float("nan")
    chi2_dof_held_out_after: float = float("nan")
    size_V: float = float("nan")
    channel_size_V: dict = dataclasses.field(default_factory=dict)
    parameters: int = 0
    source: str = ""


@dataclasses.dataclass(frozen=True)
class Region:
    """Where the residual exceeds the noise (a channel, a part of the field, a time span).

    Attributes
    ----------
    kind : str
        ``channel``, ``attitude``, ``time`` ...
    text : str
        In words, with the figures.
    significance : float
        How far above the noise.
    """

    kind: str
    text: str = ""
    significance: float = float("nan")


def _none_as_nan(d: Mapping[str, Any]) -> dict:
    return {k: (float("nan") if v is None else v) for k, v in d.items()}


class Diagnosis:
    """The result of :func:`quadsun.diagnose`: typed fields over the command's report.json.

    Attributes
    ----------
    verdict : str
        The finding in words.
    classification : str
        ``explained``, ``found``, ``partial``, ``described`` or ``unexplained``.
    explained : bool
        The fitted model fits the recording to the noise with plausible parameters.
    effects : list of Effect
        The library effects named.
    partial : list of Effect
        Effects that explain part of the mismatch only.
    rejected : list of Rejected
        Candidates tried and not named, each with the reason.
    not_tried : dict of str to str
        Candidates not tried on this recording, with the reason.
    signatures : list of Signature
        What the library leaves, modelled from the data.
    baseline, final : FitQuality
        The nominal model's fit and the fitted model's.
    noise_sigma_V : float
        The noise sigma [V] per channel the scores use.
    noise_method : str
        How it was obtained.
    samples : dict
        ``total``, ``used``, ``skipped``, ``untested`` and the skip reasons.
    regions, unexplained : list of Region
        Where the nominal model misses; what the fitted model still misses.
    fit_notes : list of str
        Fits that did not converge, with how they stopped.
    angle_accuracy : dict
        Sun-angle accuracy the nominal and fitted models predict and the recording gives.
    truthless : bool
        Diagnosed without attitude.
    recording, model, selection : str
        What was diagnosed, against which model, which rows.
    fitted_scenario : Scenario
        The nominal scenario with the found effects enabled at their fitted values (and the
        signatures as an empirical effect): ``d.fitted_scenario.simulate()`` reproduces the fit.
    report : dict
        report.json's full content (stages, every round's scores ...).
    markdown : str
        report.md's text.
    """

    def __init__(self, report: Mapping[str, Any], fitted_toml: str, markdown: str = ""):
        r = dict(report)
        self.report = r
        self.markdown = markdown
        self.fitted_toml = fitted_toml
        self.verdict = r.get("verdict", "")
        self.classification = r.get("classification", "")
        self.explained = bool(r.get("explained", False))
        self.truthless = bool(r.get("truthless", False))
        self.recording = r.get("recording", "")
        self.model = r.get("model", "")
        self.selection = r.get("selection", "")
        self.noise_sigma_V = float(r.get("noise_sigma_V", float("nan")) or float("nan"))
        self.noise_method = r.get("noise_method", "")
        self.samples = dict(r.get("samples", {}))
        self.baseline = FitQuality(**_fields(FitQuality, _none_as_nan(r.get("baseline", {}))))
        self.final = FitQuality(**_fields(FitQuality, _none_as_nan(r.get("final", {}))))

        def effect(e):
            return Effect(**_fields(Effect, e, rms_after_V="rms_after"))

        self.effects = [effect(e) for e in r.get("effects", [])]
        self.partial = [effect(e) for e in r.get("partial", [])]
        self.rejected = [Rejected(**_fields(Rejected, e)) for e in r.get("rejected", [])]
        self.not_tried = {e["name"]: e.get("reason", "") for e in r.get("not_tried", [])}
        self.signatures = [Signature(**_fields(Signature, _none_as_nan(s)))
                           for s in r.get("signatures", [])]
        self.regions = [Region(**_fields(Region, x)) for x in r.get("regions", [])]
        self.unexplained = [Region(**_fields(Region, x)) for x in r.get("unexplained", [])]
        self.fit_notes = list(r.get("fit_notes", []))
        self.angle_accuracy = dict(r.get("angle_accuracy", {}))

    @property
    def fitted_scenario(self):
        """The fitted model as a :class:`Scenario` (a new one each time; fitted.toml's text)."""
        from ._api import Scenario

        return Scenario.from_toml(self.fitted_toml, name="<fitted by diagnose>")

    def __repr__(self) -> str:
        named = ", ".join(e.name for e in self.effects) or "no effect"
        return (f"<quadsun.Diagnosis {self.classification}: {named}; chi2/dof "
                f"{self.baseline.chi2_dof:.3g} -> {self.final.chi2_dof:.3g}"
                + (f"; {len(self.signatures)} signature(s)" if self.signatures else "") + ">")

    def to_dict(self) -> dict:
        """report.json's content (the command line's keys).

        Returns
        -------
        dict
        """
        return json.loads(json.dumps(self.report))

    def save(self, folder: str | os.PathLike[str]) -> None:
        """Write report.json, report.md and fitted.toml into ``folder`` (made if needed).

        report.json is written last (its presence means the folder is complete), each file to
        a temporary name and renamed, as the command line does. :meth:`load` reads it back.

        Parameters
        ----------
        folder : str or os.PathLike
            The report folder.
        """
        d = Path(os.fspath(folder))
        d.mkdir(parents=True, exist_ok=True)
        for name, text in (("fitted.toml", self.fitted_toml), ("report.md", self.markdown),
                           ("report.json", json.dumps(self.report, indent=2) + "\n")):
            tmp = d / (name + ".tmp")
            tmp.write_text(text)
            os.replace(tmp, d / name)

    @classmethod
    def load(cls, folder: str | os.PathLike[str]) -> "Diagnosis":
        """Read a report folder (``quadsun diagnose --report DIR`` or :meth:`save`).

        Parameters
        ----------
        folder : str or os.PathLike
            The folder holding report.json and fitted.toml.

        Returns
        -------
        Diagnosis

        Raises
        ------
        MissingFileError
            Without report.json or fitted.toml there.
        """
        d = Path(_path(folder, "folder"))
        for name in ("report.json", "fitted.toml"):
            if not (d / name).exists():
                raise MissingFileError(2, f"folder: {d / name}: no such file (not a report "
                                          "folder, or one left incomplete)")
        md = d / "report.md"
        return cls(json.loads((d / "report.json").read_text()), (d / "fitted.toml").read_text(),
                   md.read_text() if md.exists() else "")
