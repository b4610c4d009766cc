"""Results as scientists use them (issue 37, items 1 and 2), each test run from a temporary folder
outside the source tree: arrays in a mapping with their attributes, attribute access, copies that
keep the type, a short repr, DataFrames; HDF5 save/load in the command line's format (the CLI
reads what Python wrote, Python reads what the CLI wrote); xarray coordinates that index exactly,
cone sets on theta/phi, time series indexed by t, CF attributes; the diagnosis as typed fields with
a fitted scenario ready to simulate, saved and loaded."""
import copy
import json
import os
import pickle
import subprocess
from pathlib import Path

import numpy as np
import pytest

import quadsun

SOURCE = Path(__file__).resolve().parents[2]
BINARY = os.environ.get("QUADSUN_BINARY", str(SOURCE / "build" / "quadsun"))


@pytest.fixture(autouse=True)
def outside_the_tree(tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)


def small(n=21, sets=()):
    return quadsun.scenario("horyu4", [f"attitudes.alpha_x_deg.n={n}",
                                       f"attitudes.alpha_y_deg.n={n}", *sets])


# --- the mapping and its attributes ------------------------------------------------------------

def test_results_hold_arrays_only_with_the_rest_as_attributes():
    s = small()
    m = quadsun.errormap(s)
    assert all(isinstance(v, np.ndarray) for v in m.values())
    shapes = {k: v.shape for k, v in m.items()}  # fails on a dict holding stats or a calibration
    assert shapes["signals"] == (441, 4) and shapes["error"] == (441,)
    assert isinstance(m.stats, dict) and "fine_fov" in m.stats
    assert isinstance(m.calibration, quadsun.Calibration)
    assert m.grid_shape == (21, 21) and m.units["error"] == "deg"
    with pytest.raises(KeyError, match="attribute of the results"):
        m["stats"]
    assert m.error is m["error"] and m.signals is m["signals"]
    with pytest.raises(AttributeError, match="no array or attribute 'nonsense'"):
        m.nonsense
    np.savez(Path("m.npz"), **m)
    assert set(np.load("m.npz").files) == set(m)


def test_copy_and_union_keep_the_type_and_the_attributes():
    m = quadsun.errormap(small())
    for other in (m.copy(), copy.copy(m), m | {"extra": np.zeros(441)},
                  {"extra": np.zeros(441)} | m, pickle.loads(pickle.dumps(m))):
        assert type(other) is quadsun.Results
        assert other.grid_shape == m.grid_shape and other.stats == m.stats
        assert set(other.axes) == {"alpha_y", "alpha_x"}
        assert np.array_equal(other["error"], m["error"], equal_nan=True)
    c = m.copy()
    c["error"] = np.zeros(441)
    assert not np.array_equal(m["error"], c["error"])


def test_the_repr_is_short_and_says_what_is_there():
    r = repr(small().simulate())
    assert len(r) < 300, r
    assert r.startswith("<quadsun.Results 441 points, alpha_y 21 x alpha_x 21: sun, t,")
    assert "signals" in r and "stats" not in r
    assert "; stats, calibration>" in repr(quadsun.errormap(small()))


def test_results_become_a_dataframe_with_the_files_column_names():
    pd = pytest.importorskip("pandas")
    est = quadsun.calibrate(small()).process(small().simulate().signals)
    df = est.to_dataframe()
    assert isinstance(df, pd.DataFrame) and len(df) == 441
    assert {"sun_x", "sun_y", "sun_z", "alpha_x", "spot_centre_x_D", "flags"} <= set(df.columns)
    assert np.array_equal(df["sun_y"].to_numpy(), est.sun[:, 1], equal_nan=True)
    sim = small().simulate().to_dataframe()
    assert {"A", "B", "C", "D", "ideal_A", "areas_gap_AB"} <= set(sim.columns)


def test_flag_and_status_names_for_whole_arrays():
    s = small(sets=["effects.saturation.enabled=true", "effects.saturation.U_sat_V=1.2"])
    out = s.simulate()
    names = quadsun.Status.of(out.status)
    assert names.shape == out.status.shape
    k = int(np.flatnonzero(out.status & quadsun.Status.SATURATED)[0])
    assert quadsun.Status.SATURATED in names[k]
    assert quadsun.Status.of(np.uint32(0)) == quadsun.Status(0)
    est = quadsun.calibrate(s).process(out.signals)
    assert quadsun.Flags.of(est.flags.reshape(21, 21)).shape == (21, 21)
    with pytest.raises(TypeError, match="integer bit masks"):
        quadsun.Flags.of(np.array([0.5]))


# --- HDF5 in the command line's format --------------------------------------------------------

def test_saved_results_load_back_equal_and_the_cli_reads_them():
    s = small()
    out = s.simulate()
    out.save("sim.h5")
    back = quadsun.Results.load("sim.h5")
    assert set(back) == set(out) and back.grid_shape == out.grid_shape
    for k in out:
        assert np.array_equal(back[k], out[k], equal_nan=True), k
        assert back[k].dtype == out[k].dtype, k
    assert list(back.axes) == ["alpha_y", "alpha_x"]
    assert quadsun.Scenario.from_toml(back.scenario_toml).to_toml() == s.to_toml()
    assert not Path("sim.h5.tmp").exists()
    # The command line takes the file as a recording.
    r = subprocess.run([BINARY, "calibrate", str(SOURCE / "scenarios" / "horyu4.toml"),
                        "--recording", "sim.h5", "--out", "cal.toml"],
                       capture_output=True, text=True)
    assert r.returncode == 0, r.stderr
    assert quadsun.Calibration.load("cal.toml").algorithm == "poly"


def test_the_cli_files_load_as_the_python_calls_results():
    s = small()
    subprocess.run([BINARY, "simulate", str(SOURCE / "scenarios" / "horyu4.toml"),
                    "--set", "attitudes.alpha_x_deg.n=21", "--set", "attitudes.alpha_y_deg.n=21",
                    "--out", "cli.h5"], check=True, capture_output=True)
    cli, py = quadsun.Results.load("cli.h5"), s.simulate()
    assert cli.grid_shape == (21, 21)
    assert np.array_equal(cli.axes["alpha_x"], py.axes["alpha_x"])
    for k in ("signals", "ideal", "areas", "status", "sun", "spot_centre"):
        assert np.array_equal(cli[k], py[k]), k
    subprocess.run([BINARY, "errormap", str(SOURCE / "scenarios" / "horyu4.toml"),
                    "--set", "attitudes.alpha_x_deg.n=21", "--set", "attitudes.alpha_y_deg.n=21",
                    "--png", "none", "--out", "map.h5"], check=True, capture_output=True)
    m, pm = quadsun.Results.load("map.h5"), quadsun.errormap(s)
    assert m.stats == pm.stats and m.fine.dtype == bool
    # The same calibration (its header names the scenario file each was made from).
    assert m.calibration.to_toml().split("[design]")[1] == \
        pm.calibration.to_toml().split("[design]")[1]
    assert np.array_equal(m["error"], pm["error"], equal_nan=True)


def test_load_refuses_what_is_not_a_complete_results_file():
    Path("text.h5").write_text("not hdf5")
    with pytest.raises(quadsun.BadValueError, match="not an HDF5 file"):
        quadsun.Results.load("text.h5")
    with pytest.raises(FileNotFoundError):
        quadsun.Results.load("nowhere.h5")


def test_scenarios_and_calibrations_save_as_toml_that_loads_back():
    s = small(sets=["effects.detector_offset.enabled=true", "effects.detector_offset.dx_mm=0.02"])
    s.save("s.toml")
    assert quadsun.Scenario.load("s.toml").to_toml() == s.to_toml()
    assert np.array_equal(quadsun.Scenario.load("s.toml").simulate().signals, s.simulate().signals)
    cal = quadsun.calibrate(s, algorithm="poly_gap")
    cal.save(Path("cal.toml"))
    assert quadsun.Calibration.load("cal.toml").to_toml() == cal.to_toml()
    assert not Path("cal.toml.tmp").exists()


# --- xarray -----------------------------------------------------------------------------------

def test_grid_coordinates_are_the_grids_values_so_sel_works():
    pytest.importorskip("xarray")
    s = quadsun.scenario("horyu4")  # the default 61 x 61 grid over +-15 deg
    out = s.simulate()
    ds = out.to_xarray()
    assert ds.alpha_x.values[0] == -15.0 and ds.alpha_x.values[1] == -14.5
    point = ds.sel(alpha_x=-14.5, alpha_y=2.0)
    k = int(np.flatnonzero((out.alpha_x == -14.5) & (out.alpha_y == 2.0))[0])
    assert np.array_equal(point.signals.values, out.signals[k])
    assert np.all(np.diff(out.grid("alpha_x"), axis=1) > 0)
    assert np.all(np.diff(out.grid("alpha_x"), axis=0) == 0)  # pcolormesh sees a clean mesh
    assert ds.signals.attrs["units"] == "V" and "long_name" in ds.signals.attrs


def test_a_cone_set_has_theta_and_phi_dimensions():
    pytest.importorskip("xarray")
    cone = small(sets=["attitudes.kind=cone"])
    out = cone.simulate()
    ds = out.to_xarray()
    assert ds.signals.dims == ("theta", "phi", "channel")
    assert ds.sizes["theta"] * ds.sizes["phi"] == len(out.signals)
    for dim in ("theta", "phi"):  # the set's own axis values, exactly
        axis = cone.get(f"attitudes.{dim}_deg")
        assert np.array_equal(ds[dim].values,
                              np.linspace(axis["min"], axis["max"], axis["n"])), dim
    k = 3 * ds.sizes["phi"] + 5  # point (theta 3, phi 5), the slow axis first
    assert np.array_equal(ds.signals.isel(theta=3, phi=5).values, out.signals[k])
    assert out.grid_shape == (ds.sizes["theta"], ds.sizes["phi"])


def test_a_time_series_is_indexed_by_t():
    pytest.importorskip("xarray")
    spin = quadsun.scenario("horyu4_spin", ["attitudes.duration_s=50"])
    out = spin.simulate()
    assert out.time_series
    ds = out.to_xarray()
    assert ds.signals.dims == ("t", "channel") and "t" in ds.indexes
    assert np.array_equal(ds.sel(t=out.t[5]).signals.values, out.signals[5])
    assert ds.alpha_x.dims == ("t",)


def test_status_and_flags_carry_cf_flag_attributes():
    pytest.importorskip("xarray")
    m = quadsun.errormap(small())
    ds = m.to_xarray()
    for name, bits in (("status", quadsun.Status), ("flags", quadsun.Flags)):
        a = ds[name].attrs
        assert list(a["flag_masks"]) == [int(b) for b in bits]
        assert a["flag_meanings"].split() == [b.name for b in bits]
        assert "units" not in a
    assert json.loads(ds.attrs["stats"]) == m.stats


# --- the diagnosis ----------------------------------------------------------------------------

@pytest.fixture(scope="module")
def offset_diagnosis():
    nominal = small(31)
    truth = small(31, ["effects.detector_offset.enabled=true",
                       "effects.detector_offset.dx_mm=0.03"])
    return nominal, truth, quadsun.diagnose(nominal, truth.simulate())


def test_the_diagnosis_is_typed_without_duplicate_fields(offset_diagnosis):
    nominal, truth, d = offset_diagnosis
    assert isinstance(d, quadsun.Diagnosis) and d.explained
    assert [e.name for e in d.effects] == ["detector_offset"]
    e = d.effects[0]
    assert isinstance(e, quadsun.Effect)
    assert abs(e.parameters["effects.detector_offset.dx_mm"] - 0.03) < 0.002
    assert e.uncertainties["effects.detector_offset.dx_mm"] > 0
    assert e.profiled == []  # with sun vectors no sigma is taken from a profile
    assert isinstance(d.final, quadsun.FitQuality) and d.final.chi2_dof < d.baseline.chi2_dof
    assert all(isinstance(r, quadsun.Rejected) for r in d.rejected)
    assert all(isinstance(r, quadsun.Region) for r in d.regions)
    assert isinstance(d.not_tried, dict)
    fields = [k for k in vars(d) if not k.startswith("_")]
    assert "noise_sigma" not in fields and "rms" not in vars(d.final)
    assert len(repr(d)) < 200 and "detector_offset" in repr(d)


def test_the_fitted_scenario_simulates_the_fit(offset_diagnosis):
    nominal, truth, d = offset_diagnosis
    fitted = d.fitted_scenario
    assert isinstance(fitted, quadsun.Scenario)
    assert fitted.get("effects.detector_offset.enabled") is True
    rec = truth.simulate()
    before = np.sqrt(np.mean((nominal.simulate().ideal - rec.signals) ** 2))
    after = np.sqrt(np.mean((fitted.simulate().ideal - rec.signals) ** 2))
    assert after < 0.2 * before and after < 3 * d.noise_sigma_V


def test_a_diagnosis_saves_and_loads_and_reads_a_cli_report(offset_diagnosis):
    nominal, truth, d = offset_diagnosis
    d.save("report")
    back = quadsun.Diagnosis.load("report")
    assert back.verdict == d.verdict and back.effects == d.effects
    assert back.fitted_scenario.to_toml() == d.fitted_scenario.to_toml()
    truth.simulate().save("rec.h5")
    nominal.save("nominal.toml")
    r = subprocess.run([BINARY, "diagnose", "nominal.toml", "rec.h5", "--report", "cli"],
                       capture_output=True, text=True)
    assert r.returncode == 0, r.stderr
    cli = quadsun.Diagnosis.load("cli")
    assert [e.name for e in cli.effects] == ["detector_offset"]
    assert cli.effects[0].parameters == d.effects[0].parameters
    with pytest.raises(FileNotFoundError, match="not a report folder"):
        quadsun.Diagnosis.load(".")
