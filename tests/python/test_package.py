"""The package as scientists use one (issue 23): its version; signatures that inspect.signature
sees and numpydoc docstrings on every public function, class, method and property; exceptions by
kind naming the Python parameter; conflicting arguments refused; what numpy code passes (PathLike,
broadcasting, empty arrays); results that keep their units, axes and bit names; scenarios and
calibrations that copy and pickle (multiprocessing); the effect table; Ctrl-C inside long calls."""
import copy
import inspect
import json
import multiprocessing
import os
import pathlib
import pickle
import re
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest

import quadsun

SOURCE = Path(__file__).resolve().parents[2]
HORYU4 = SOURCE / "scenarios" / "horyu4.toml"
DEV_NULL = SOURCE / "tests" / "data" / "recordings" / "dev_null" / "recording.csv"
BINARY = os.environ.get("QUADSUN_BINARY", str(SOURCE / "build" / "quadsun"))


def small(n=21):
    return quadsun.Scenario.load(HORYU4, [f"attitudes.alpha_x_deg.n={n}",
                                          f"attitudes.alpha_y_deg.n={n}"])


def public_callables():
    """(qualified name, object) of every public function, class, method and property."""
    for name in quadsun.__all__:
        obj = getattr(quadsun, name)
        if inspect.isfunction(obj):
            yield name, obj
        elif inspect.isclass(obj) and obj.__module__ == "quadsun":
            yield name, obj
            for attr, member in vars(obj).items():
                if attr.startswith("_"):
                    continue
                if isinstance(member, (property, classmethod, staticmethod)) or \
                        inspect.isfunction(member):
                    yield f"{name}.{attr}", getattr(obj, attr) if not isinstance(
                        member, property) else member


def test_version_is_the_projects():
    text = (SOURCE / "CMakeLists.txt").read_text()
    assert re.search(r"project\(quadsun VERSION ([0-9.]+)", text).group(1) == quadsun.__version__


def test_py_typed_ships_with_the_package():
    assert (Path(quadsun.__file__).parent / "py.typed").exists()


def test_every_public_callable_has_a_signature_and_a_numpydoc_docstring():
    checked = 0
    for name, obj in public_callables():
        doc = inspect.getdoc(obj) or ""
        assert doc.strip(), f"{name}: no docstring"
        if isinstance(obj, property) or inspect.isclass(obj):
            checked += 1
            continue
        sig = inspect.signature(obj)  # a Python signature, not a builtin's
        params = [p for p in sig.parameters if p not in ("self", "cls")]
        if params and not name.endswith(("copy", "to_toml")):
            assert "Parameters\n----------" in doc, f"{name}: no Parameters section"
            for p in params:
                if p in ("memo",):
                    continue
                assert re.search(rf"\b{p}\b", doc), f"{name}: parameter {p} not documented"
        if sig.return_annotation not in (inspect.Signature.empty, None, "None") and params:
            assert "Returns\n-------" in doc, f"{name}: no Returns section"
        checked += 1
    assert checked >= 30


def test_paths_may_be_path_like():
    class Custom(os.PathLike):
        def __fspath__(self):
            return str(HORYU4)

    for p in (pathlib.Path(HORYU4), Custom(), str(HORYU4)):
        assert quadsun.Scenario.load(p).name == "horyu4"


def test_public_names_belong_to_the_package():
    assert quadsun.Scenario.__module__ == "quadsun"
    assert quadsun.Error.__module__ == "quadsun"
    assert inspect.getmodule(quadsun.Scenario) is quadsun


# --- exceptions by kind ------------------------------------------------------------------------

def test_errors_are_of_their_kind_and_name_the_python_parameter(tmp_path):
    missing = tmp_path / "nowhere.toml"
    with pytest.raises(FileNotFoundError) as e:
        quadsun.Scenario.load(missing)
    assert isinstance(e.value, quadsun.Error) and str(missing) in str(e.value)
    with pytest.raises(FileNotFoundError):
        quadsun.Calibration.load(tmp_path / "none.toml")
    with pytest.raises(FileNotFoundError):
        quadsun.calibrate(small(), tmp_path / "none.csv")
    with pytest.raises(TypeError) as e:
        quadsun.Scenario.load(3)
    assert isinstance(e.value, quadsun.Error) and "path" in str(e.value)
    with pytest.raises(TypeError, match="scenario: expected a quadsun.Scenario"):
        quadsun.calibrate("scenarios/horyu4.toml")
    with pytest.raises(TypeError, match="threads: expected an integer"):
        small().simulate(threads=1.5)
    with pytest.raises(TypeError, match="signals: expected numbers"):
        quadsun.calibrate(small()).process([["a", "b", "c", "d"]])
    with pytest.raises(TypeError, match=r"set\('sensor.height_mm', ...\): expected a bool"):
        small().set("sensor.height_mm", object())
    with pytest.raises(ValueError) as e:
        small().set("sensor.height_mm", -1.0)
    assert isinstance(e.value, quadsun.BadValueError)
    with pytest.raises(ValueError) as e:
        quadsun.calibrate(small(), DEV_NULL, invert=True)
    assert "reference_V" in str(e.value) and "--" not in str(e.value)
    with pytest.raises(ValueError, match="radius"):
        quadsun.errormap(small(), radius=-1.0)
    with pytest.raises(KeyError) as e:
        small().get("sensor.heigth_mm")
    assert isinstance(e.value, quadsun.Error) and "height_mm" in str(e.value)


def test_a_refusal_carries_its_kind_file_line_and_key_as_data(tmp_path):
    # The class from the core's kind, not from its words; where, as attributes.
    bad = tmp_path / "typo.toml"
    bad.write_text('[sensor]\nheight_mm = 1.5\npinhole_diamter_mm = 0.3\n')
    with pytest.raises(quadsun.BadKeyError) as e:
        quadsun.Scenario.load(bad)
    assert (e.value.file, e.value.line, e.value.key) == (str(bad), 3, "sensor.pinhole_diamter_mm")
    bad.write_text('[sensor]\nheight_mm = "high"\n')
    with pytest.raises(quadsun.BadTypeError) as e:
        quadsun.Scenario.load(bad)
    assert (e.value.line, e.value.key) == (2, "sensor.height_mm")
    bad.write_text('[sensor]\nheight_mm = nan\n')
    with pytest.raises(quadsun.BadValueError) as e:
        quadsun.Scenario.load(bad)
    assert (e.value.line, e.value.key) == (2, "sensor.height_mm")


def test_conflicting_arguments_are_refused():
    s = small()
    cal = quadsun.calibrate(s, algorithm="poly2d")
    with pytest.raises(ValueError, match="algorithm: 'poly' conflicts with calibration"):
        quadsun.errormap(s, cal, algorithm="poly")
    with pytest.raises(ValueError, match="where: apply to a recording"):
        quadsun.calibrate(s, where="t > 1")
    with pytest.raises(ValueError, match="k: apply only with compensate_saturation=True"):
        quadsun.calibrate(s, k=0.1)
    # Given once, each is accepted.
    assert quadsun.errormap(s, cal).calibration.algorithm == "poly2d"
    assert quadsun.errormap(s, algorithm="poly2d").calibration.algorithm == "poly2d"


# --- what numpy code passes --------------------------------------------------------------------

def test_areas_broadcast_and_empty_in_gives_empty_out():
    cx = np.linspace(-0.8, 0.8, 3).reshape(3, 1)
    cy = np.linspace(-0.5, 0.5, 4).reshape(1, 4)
    a = quadsun.areas(cx, cy, 1.0)
    assert a.shape == (3, 4, 10)
    for i in range(3):
        for j in range(4):
            assert np.array_equal(a[i, j], quadsun.areas(cx[i, 0], cy[0, j], 1.0))
    assert np.allclose(a.sum(axis=-1), np.pi * 0.25, rtol=0, atol=1e-15)
    assert quadsun.areas(np.zeros(0), 0.0, 1.0).shape == (0, 10)
    assert quadsun.areas(np.float32(0.1), np.int64(0), np.float32(1.0)).shape == (10,)
    with pytest.raises(ValueError, match="do not broadcast"):
        quadsun.areas(np.zeros(3), np.zeros(4), 1.0)


def test_process_takes_one_sample_and_empty_arrays():
    cal = quadsun.calibrate(small())
    out = small().simulate()
    many = cal.process(out["signals"].astype(np.float32))
    one = cal.process(out["signals"][200])
    assert isinstance(one["flags"], quadsun.Flags)
    assert one["alpha_x"] == cal.process(out["signals"][200:201])["alpha_x"][0]
    assert many["alpha_x"].shape == (441,)
    empty = cal.process(np.zeros((0, 4)))
    assert empty["alpha_x"].shape == (0,) and empty["sun"].shape == (0, 3)
    none = small().simulate(np.zeros((0, 3)))
    assert none["signals"].shape == (0, 4) and none["areas"].shape == (0, 10)


# --- results that keep their meaning -----------------------------------------------------------

def test_results_carry_the_units_of_the_hdf5_files(tmp_path):
    h5py = pytest.importorskip("h5py")
    s = small()
    out = s.simulate()
    m = quadsun.errormap(s)
    subprocess.run([BINARY, "simulate", str(HORYU4), "--set", "attitudes.alpha_x_deg.n=21",
                    "--set", "attitudes.alpha_y_deg.n=21", "--out", str(tmp_path / "s.h5"),
                    "--quiet"], check=True)
    subprocess.run([BINARY, "errormap", str(HORYU4), "--set", "attitudes.alpha_x_deg.n=21",
                    "--set", "attitudes.alpha_y_deg.n=21", "--out", str(tmp_path / "m.h5")],
                   check=True, capture_output=True)
    compared = 0
    for result, file in ((out, "s.h5"), (m, "m.h5")):
        with h5py.File(tmp_path / file) as h:
            for name, ds in h.items():
                if "units" in ds.attrs and name in result:
                    units = ds.attrs["units"]
                    units = units.decode() if isinstance(units, bytes) else units
                    assert result.units[name] == units, name
                    compared += 1
    assert compared >= 15


def test_status_and_flags_are_named_bits():
    s = quadsun.Scenario.load(HORYU4)
    out = s.simulate()
    coarse = (out["status"] & quadsun.Status.COARSE) != 0
    assert np.array_equal(coarse, (out["lit"] < 3) & ((out["status"] & quadsun.Status.INVALID_SUN) == 0))
    k = int(np.flatnonzero(coarse)[0])
    assert quadsun.Status.COARSE in quadsun.Status(int(out["status"][k]))
    est = quadsun.calibrate(s).process(out["signals"])
    assert np.array_equal(est["valid"], (est["flags"] & (quadsun.Flags.DARK | quadsun.Flags.COARSE)) == 0)
    assert isinstance(quadsun.Flags.COARSE, int)


def test_grid_results_have_their_shape_and_axes():
    xr = pytest.importorskip("xarray")
    s = quadsun.Scenario.load(HORYU4, ["attitudes.alpha_x_deg.n=31",
                                       "attitudes.alpha_y_deg.n=21"])
    m = quadsun.errormap(s)
    assert m.grid_shape == (21, 31)
    ds = m.to_xarray()
    assert isinstance(ds, xr.Dataset)
    assert ds["error"].dims == ("alpha_y", "alpha_x")
    assert ds["signals"].dims == ("alpha_y", "alpha_x", "channel")
    assert list(ds["channel"].values) == ["A", "B", "C", "D"]
    assert ds["error"].attrs["units"] == "deg" and ds["alpha_x"].attrs["units"] == "deg"
    # The value at a named angle is the point with that angle.
    k = int(np.flatnonzero((np.isclose(m["alpha_x"], 2.0)) & np.isclose(m["alpha_y"], -3.0))[0])
    assert ds["error"].sel(alpha_x=2.0, alpha_y=-3.0, method="nearest").item() == m["error"][k]
    assert json.loads(ds.attrs["stats"]) == m.stats
    sim = s.simulate().to_xarray()
    assert sim["areas"].dims == ("alpha_y", "alpha_x", "piece")
    assert list(sim["piece"].values) == list(quadsun.PIECES)
    # Not a grid: one sample axis, the angles as coordinates.
    sun = np.array([[0, 0, 1.0], [0.05, 0, np.sqrt(1 - 0.0025)]])
    free = s.simulate(sun).to_xarray()
    assert free["signals"].dims == ("sample", "channel") and "alpha_x" in free.coords


# --- scenarios: get, copy, pickle, effects -----------------------------------------------------

def _simulate_in_child(scenario):
    return scenario.simulate()["signals"]


def test_scenarios_get_copy_and_pickle_and_multiprocessing_works():
    s = small().set("sensor.pinhole_diameter_mm", np.float32(1.25))
    assert s.get("sensor.pinhole_diameter_mm") == 1.25
    assert s.get("effects.noise.sigma_V") == 0.002
    assert s.get("effects.noise")["enabled"] is True
    c = copy.copy(s).set("sensor.height_mm", 2.0)
    assert s.get("sensor.height_mm") == 3.16 and c.get("sensor.height_mm") == 2.0
    assert copy.deepcopy(c).to_toml() == c.to_toml()
    p = pickle.loads(pickle.dumps(c))
    assert p.to_toml() == c.to_toml()
    t = quadsun.Scenario.from_toml(HORYU4.read_text(), "text.toml", ["seed=5"])
    assert pickle.loads(pickle.dumps(t)).seed == 5
    with multiprocessing.get_context("spawn").Pool(2) as pool:
        got = pool.map(_simulate_in_child, [s, c])
    assert np.array_equal(got[0], s.simulate()["signals"])
    assert np.array_equal(got[1], c.simulate()["signals"])
    cal = quadsun.calibrate(s)
    assert pickle.loads(pickle.dumps(cal)).to_toml() == cal.to_toml()
    assert copy.copy(cal).to_toml() == cal.to_toml()


def test_the_effect_table_lists_every_switch_with_units_and_defaults():
    table = quadsun.effects()
    switches = [k for k in table if k not in ("sensor", "irradiance")]
    header = (SOURCE / "models" / "effects.h").read_text()
    in_header = re.findall(r"f\(c\.(?:optics|irradiance|electronics)\.(\w+)\);", header)
    assert switches == in_header  # the chain order of ForEachEffect
    offset = dict((k, (u, d)) for k, u, d in table["detector_offset"])
    assert offset["effects.detector_offset.dx_mm"] == ("mm", 0.0)
    assert offset["effects.detector_offset.enabled"][1] is False
    s = small()
    for key, unit, default in table["noise"]:
        assert s.get(key) == (0.002 if key.endswith("sigma_V") else s.get(key))
    assert list(s.effects) == [k for k in switches if k in s.effects]
    assert s.effects["noise"]["sigma_V"] == 0.002


# --- Ctrl-C inside long calls ------------------------------------------------------------------

CHILD = r"""
import sys, time, quadsun
scenarios, call = sys.argv[1], sys.argv[2]
s = quadsun.Scenario.load(scenarios + "/horyu4.toml", ["attitudes.alpha_x_deg.n=4001",
                                                        "attitudes.alpha_y_deg.n=4001"])
if call == "diagnose":  # 175 000 samples of a spin with a planted offset: several seconds
    spin = scenarios + "/horyu4_spin.toml"
    recording = quadsun.Scenario.load(spin, ["attitudes.duration_s=200000",
                                             "effects.detector_offset.enabled=true",
                                             "effects.detector_offset.dx_mm=0.02"]).simulate(
        areas=False)
print("started", flush=True)
t0 = time.monotonic()
try:
    if call == "simulate":
        s.simulate(areas=False, threads=1)
    elif call == "errormap":
        quadsun.errormap(s, threads=1)
    else:
        quadsun.diagnose(quadsun.Scenario.load(spin), recording, threads=1)
    print("finished", time.monotonic() - t0, flush=True)
except KeyboardInterrupt:
    print("interrupted", time.monotonic() - t0, flush=True)
"""


@pytest.mark.parametrize("call", ["simulate", "errormap", "diagnose"])
def test_ctrl_c_interrupts_a_long_call(call):
    env = dict(os.environ)
    p = subprocess.Popen([sys.executable, "-c", CHILD, str(SOURCE / "scenarios"), call],
                         stdout=subprocess.PIPE, text=True, env=env)
    assert p.stdout.readline().strip() == "started"
    time.sleep(1.0)
    sent = time.monotonic()
    p.send_signal(signal.SIGINT)
    out, _ = p.communicate(timeout=60)
    waited = time.monotonic() - sent
    # Uninterrupted: 1.6e7 points, tens of seconds; the diagnosis ~10 s (1 thread here).
    assert out.startswith("interrupted"), out
    assert waited < 5, waited


# --- the real-recording rough edges, through the CLI and the module ----------------------------

def test_the_row_selection_is_recorded_in_the_diagnosis_and_its_fitted_toml(tmp_path):
    where = "abs(alpha_x_deg) <= 10"
    report = quadsun.diagnose(quadsun.Scenario.load(HORYU4), DEV_NULL, where=where,
                              report=tmp_path / "r")
    assert report.selection == f"--where '{where}'"
    first = (tmp_path / "r" / "fitted.toml").read_text().splitlines()[0]
    assert first.endswith(f"rows --where '{where}'"), first
    assert quadsun.diagnose(quadsun.Scenario.load(HORYU4), DEV_NULL).selection == ""


def test_calibrate_summaries_say_what_their_figures_leave_out(tmp_path):
    run = subprocess.run([BINARY, "calibrate", str(HORYU4), "--algorithm", "lut", "--out",
                          str(tmp_path / "c.toml")], capture_output=True, text=True, check=True)
    assert "a look-up table of 61 x 61 nodes (no fit residual)" in run.stderr, run.stderr
    assert "condition number" not in run.stderr
    got = re.search(r"over (\d+) samples \((\d+) got no angle\)", run.stderr)
    assert got and int(got.group(1)) + int(got.group(2)) == 3721, run.stderr


def test_average_repeats_reaches_the_module():
    s = small(21)
    out = s.simulate()
    rec = {"sun": np.repeat(out["sun"], 3, axis=0), "signals": np.repeat(out["signals"], 3, axis=0)}
    cal = quadsun.calibrate(s, out, algorithm="poly2d")
    p = cal.process_recording(rec, average_repeats=True)
    assert p["alpha_x"].shape == (441,)  # three repeats of each direction: one sample
    assert np.allclose(p["alpha_x"], cal.process(out["signals"])["alpha_x"], rtol=0, atol=1e-9,
                       equal_nan=True)
    assert quadsun.calibrate(s, rec, algorithm="poly2d", average_repeats=True).warnings == []


# --- the PSD detector family -------------------------------------------------------------------

def test_a_psd_scenario_simulates_calibrates_and_processes():
    # A duo-lateral PSD (docs/psd.md): its own ratio formula, (B - A)/(A + B), in x0 and in the
    # processing; noise-free, calibrated and processed, the sun comes back.
    s = quadsun.Scenario.load(SOURCE / "scenarios" / "psd_foresail1.toml")
    s.set("sensor.detector", "psd_duolateral")
    s.set("effects.noise.enabled", False)
    s.set("effects.adc.enabled", False)
    for axis in ("alpha_x_deg", "alpha_y_deg"):
        s.set(f"attitudes.{axis}.min", -30.0)
        s.set(f"attitudes.{axis}.max", 30.0)
        s.set(f"attitudes.{axis}.n", 13)
    assert s.get("sensor.detector") == "psd_duolateral"
    r = s.simulate()
    A, B = r["signals"][:, 0], r["signals"][:, 1]
    # x0 = 2 x / L, the spot at -h tan(alpha_x), inside the 4 mm area for |alpha| <= 30 deg
    expected = 2 * (-1.5 * np.tan(np.radians(r["alpha_x"]))) / 4.5
    np.testing.assert_allclose(r["x0"], (B - A) / (A + B), rtol=0, atol=1e-12)
    np.testing.assert_allclose(r["x0"], expected, rtol=0, atol=1e-12)
    est = quadsun.calibrate(s).process(r["signals"])
    assert np.all(est["valid"])
    np.testing.assert_allclose(est["sun"], r["sun"], rtol=0, atol=1e-9)


def test_shipped_scenarios_are_found_by_name_from_any_folder(tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)  # outside the source tree
    names = quadsun.scenarios()
    source = Path(__file__).resolve().parents[2] / "scenarios"
    assert names == sorted(p.relative_to(source).with_suffix("").as_posix()
                           for p in source.rglob("*.toml"))
    a = quadsun.scenario("psd_foresail1")
    b = quadsun.Scenario.load(source / "psd_foresail1.toml")
    assert a.to_toml() == b.to_toml()
    assert quadsun.scenario("horyu4.toml", ["sensor.height_mm=4"]).get("sensor.height_mm") == 4
    with pytest.raises(KeyError, match="no shipped scenario 'horyu5'.*horyu4"):
        quadsun.scenario("horyu5")
    with pytest.raises(TypeError):
        quadsun.scenario(4)


def test_the_docs_examples_run_from_another_folder(tmp_path):
    """docs/python.md's ```python blocks, each in a fresh interpreter started outside the source
    tree (the shipped scenarios found by name)."""
    text = (Path(__file__).resolve().parents[2] / "docs" / "python.md").read_text()
    blocks = re.findall(r"```python\n(.*?)```", text, re.S)
    assert len(blocks) >= 2
    env = dict(os.environ, MPLBACKEND="Agg")
    for i, code in enumerate(blocks):
        run = subprocess.run([sys.executable, "-c", code], cwd=tmp_path, env=env,
                             capture_output=True, text=True, timeout=300)
        assert run.returncode == 0, f"docs/python.md block {i + 1}:\n{code}\n{run.stderr}"
