# Type stubs of the compiled extension quadsun._quadsun (python/quadsun_module.cpp). The
# docstrings at run time are the extension's; docs/python.md describes every result.
import os
from typing import Any, Sequence

import numpy as np
import numpy.typing as npt

__version__: str
PIECES: tuple[str, ...]

_Path = str | os.PathLike[str]
_Array = npt.ArrayLike

class Error(ValueError):
    """Bad input: the command line's one-line message (file, line, key, row, column)."""

def areas(
    cx: _Array,
    cy: _Array,
    diameter: float,
    element_size: float = 1.45,
    gap: float = 0.1,
) -> npt.NDArray[np.float64]:
    """Exact areas [mm^2] of round spots on the quadrant detector.

    Parameters
    ----------
    cx, cy : array_like
        Spot centres [mm] in the detector frame (arrays of one length, or scalars).
    diameter : float
        Spot (pinhole) diameter [mm].
    element_size, gap : float
        Element side and gap between elements [mm].

    Returns
    -------
    ndarray, shape (n, 10)
        The pieces' areas in the order of ``PIECES``.
    """

class Scenario:
    """A scenario: sensor, effect switches, attitude set, seed."""

    @staticmethod
    def load(path: _Path, sets: Sequence[str] = ...) -> Scenario:
        """Load a scenario TOML file; ``sets`` are ``"dotted.key=value"`` overrides (as --set)."""
    @staticmethod
    def from_toml(text: str, name: str = "<string>", sets: Sequence[str] = ...) -> Scenario:
        """A scenario from TOML text (``name`` stands for the file in messages)."""
    def set(self, key: str, value: Any) -> Scenario:
        """Override a key (as --set key=value), validated at once; returns the scenario."""
    def to_toml(self) -> str:
        """The resolved scenario (every key) as TOML text."""
    @property
    def name(self) -> str: ...
    @property
    def seed(self) -> int: ...
    def simulate(
        self, sun: _Array | None = None, threads: int = 0, areas: bool = True
    ) -> dict[str, npt.NDArray[Any]]:
        """Run the forward model over the attitude set, or over ``sun`` ((n, 3) unit vectors).

        Returns
        -------
        dict of ndarray
            Named as the HDF5 output of ``quadsun simulate``: sun, t, alpha_x, alpha_y [deg],
            signals, ideal [V], counts, areas [mm^2], spot_centre [mm], x0, y0, lit, status.
        """

class Calibration:
    """The flight algorithm's calibrated constants."""

    @staticmethod
    def load(path: _Path) -> Calibration:
        """Read a calibration file."""
    def to_toml(self) -> str:
        """The calibration file's text."""
    @property
    def algorithm(self) -> str: ...
    @property
    def k_G(self) -> float: ...
    @property
    def warnings(self) -> list[str]: ...
    @property
    def fit_rms_mm(self) -> float: ...
    def process(self, signals: _Array, threads: int = 0) -> dict[str, npt.NDArray[Any]]:
        """The flight algorithm on (n, 4) signals [V]: sun, alpha_x, alpha_y [deg], spot_centre,
        valid, flags, lit; NaN where no angle."""
    def process_recording(
        self,
        recording: _Path | dict[str, Any],
        radius: float = 5.0,
        threshold: float = 0.1,
        channels: str = "",
        invert: bool = False,
        reference_V: float = 0.0,
        where: str = "",
        split: str = "",
        threads: int = 0,
    ) -> dict[str, Any]:
        """``quadsun process``: the estimates, plus error [deg] and stats with sun vectors."""

def calibrate(
    scenario: Scenario,
    recording: _Path | dict[str, Any] | None = None,
    algorithm: str = "poly",
    order: int = 7,
    order_2d: int = 5,
    compensate_saturation: bool = False,
    gap_aware_sum: bool = False,
    saturation_level: float = 0.0,
    k: float = -1.0,
    k_G: float = -1.0,
    channels: str = "",
    invert: bool = False,
    reference_V: float = 0.0,
    where: str = "",
    split: str = "",
    threads: int = 0,
) -> Calibration:
    """``quadsun calibrate``: from the scenario's simulated attitude set, or from a recording."""

def errormap(
    scenario: Scenario,
    calibration: Calibration | None = None,
    algorithm: str = "poly",
    radius: float = 5.0,
    threshold: float = 0.1,
    threads: int = 0,
) -> dict[str, Any]:
    """``quadsun errormap``: the angle error [deg] over the attitude set, with stats."""

def diagnose(
    scenario: Scenario,
    recording: _Path | dict[str, Any],
    truthless: bool = False,
    fit_intensity: bool = False,
    effects: Sequence[str] = ...,
    noise: float = 0.0,
    max_effects: int = 4,
    significance: float = 10.0,
    channels: str = "",
    invert: bool = False,
    reference_V: float = 0.0,
    where: str = "",
    split: str = "",
    report: str = "",
    threads: int = 0,
) -> dict[str, Any]:
    """``quadsun diagnose``: report.json's content as a dict (``report=DIR`` writes the files)."""
