"""The Python module against the command-line tool on the same input: every array bit-identical,
every report equal, every bad input the CLI's one-line message as quadsun.Error.

Run by ctest (tests/CMakeLists.txt) as: PYTHONPATH=build/python QUADSUN_BINARY=build/quadsun
/usr/bin/python3 -m pytest tests/python
"""
import json
import os
import subprocess
import sys
import threading
import time
from pathlib import Path

import h5py
import numpy as np
import pytest

import quadsun

SRC = Path(__file__).resolve().parents[2]
BIN = os.environ.get("QUADSUN_BINARY", str(SRC / "build" / "quadsun"))
HORYU4 = str(SRC / "scenarios" / "horyu4.toml")
DEV_NULL = SRC / "tests" / "data" / "recordings" / "dev_null"


def cli(*args, check=True):
    r = subprocess.run([BIN, *map(str, args)], capture_output=True, text=True)
    if check and r.returncode != 0:
        raise AssertionError(f"quadsun {' '.join(map(str, args))}: {r.stderr}")
    return r


def read_h5(path):
    with h5py.File(path, "r") as f:
        return {k: f[k][()] for k in f.keys() if isinstance(f[k], h5py.Dataset)}


def test_areas_are_the_forward_models_kernel_and_agree_with_the_geometry_command(tmp_path):
    out = tmp_path / "sim.h5"
    cli("simulate", HORYU4, "--out", out, "--quiet")
    h = read_h5(out)
    c = h["spot_centre"]
    a = quadsun.areas(c[:, 0], c[:, 1], 1.0, 1.45, 0.1)
    assert a.shape == (len(c), 10)
    assert np.array_equal(a, h["areas"])  # the batch kernel, bit for bit
    g = json.loads(cli("geometry", "--spot-x", 0.1, "--spot-y", 0.05, "--diameter", 1.0,
                       "--element-size", 1.45, "--gap", 0.1).stdout)
    one = quadsun.areas(0.1, 0.05, 1.0)  # scalar closed form vs batch kernel: <= 4 ulp acos
    assert one.shape == (10,)
    expect = [g["elements"][k] for k in "ABCD"] + [g["gaps"][k] for k in
                                                   ("AB", "BC", "CD", "DA", "ABCD")] + [g["outside"]]
    assert np.allclose(one, expect, rtol=0, atol=1e-15)
    assert quadsun.PIECES[0] == "A" and len(quadsun.PIECES) == 10


def test_simulate_equals_the_cli_with_and_without_overrides(tmp_path):
    for sets in ([], ["sensor.height_mm=6.76", "effects.detector_offset.enabled=true",
                      "effects.detector_offset.dx_mm=0.02"]):
        out = tmp_path / "sim.h5"
        cli("simulate", HORYU4, *sum((["--set", s] for s in sets), []), "--out", out, "--quiet")
        h = read_h5(out)
        sc = quadsun.Scenario.load(HORYU4)
        for s in sets:
            key, value = s.split("=")
            sc.set(key, {"true": True}.get(value, value if value == "true" else float(value)))
        r = sc.simulate(threads=1)
        for k in ("sun", "t", "alpha_x", "alpha_y", "signals", "ideal", "counts", "areas",
                  "spot_centre", "lit", "status"):
            assert np.array_equal(r[k], h[k]), (sets, k)
        for k in ("alpha_x", "alpha_y"):  # a grid's angles: exactly its axis values
            assert np.array_equal(np.unique(r[k]), r.axes[k]), (sets, k)
        assert sc.to_toml() == h["config_toml"].decode()


def test_simulate_at_the_users_directions_equals_a_file_attitude_set(tmp_path):
    rng = np.random.default_rng(7)
    v = np.column_stack([rng.uniform(-0.15, 0.15, 300), rng.uniform(-0.15, 0.15, 300),
                         np.ones(300)])
    v /= np.linalg.norm(v, axis=1)[:, None]
    att = tmp_path / "att.csv"
    with open(att, "w") as f:
        f.write("sun_x,sun_y,sun_z\n")
        for s in v:
            f.write("%.17g,%.17g,%.17g\n" % tuple(s))
    out = tmp_path / "sim.h5"
    cli("simulate", HORYU4, "--set", "attitudes.kind=file", "--set", f"attitudes.path={att}",
        "--out", out, "--quiet")
    h = read_h5(out)
    r = quadsun.Scenario.load(HORYU4).simulate(h["sun"])
    assert np.array_equal(r["signals"], h["signals"])
    assert np.array_equal(r["areas"], h["areas"])


def test_calibrate_and_process_equal_the_cli(tmp_path):
    rec = DEV_NULL / "recording.csv"
    for alg in ("poly", "poly_gap", "poly2d", "lut"):
        cal_file = tmp_path / f"{alg}.toml"
        cli("calibrate", HORYU4, "--recording", rec, "--algorithm", alg, "--out", cal_file)
        sc = quadsun.Scenario.load(HORYU4)
        cal = quadsun.calibrate(sc, str(rec), algorithm=alg)
        assert cal.to_toml() == cal_file.read_text(), alg
        assert quadsun.Calibration.load(str(cal_file)).to_toml() == cal.to_toml()
        # process: the CLI's per-sample angles and its statistics.
        out = tmp_path / f"{alg}.h5"
        stats = json.loads(cli("process", cal_file, rec, "--out", out).stdout)
        h = read_h5(out)
        p = cal.process_recording(str(rec))
        assert np.array_equal(p["alpha_x"], h["est_alpha_x_deg"], equal_nan=True), alg
        assert np.array_equal(p["error"], h["error_deg"], equal_nan=True), alg
        assert p.stats == stats, alg
        # From arrays: the same estimates.
        data = np.genfromtxt(rec, delimiter=",", names=True)
        signals = np.column_stack([data[c] for c in "ABCD"])
        q = cal.process(signals)
        assert np.array_equal(q["sun"], p["sun"], equal_nan=True), alg
    # A calibration from arrays is the calibration from the file it came from.
    sun = np.column_stack([data[c] for c in ("sun_x", "sun_y", "sun_z")])
    a = quadsun.calibrate(sc, {"sun": sun, "signals": signals}, algorithm="poly2d")
    b = quadsun.calibrate(sc, str(rec), algorithm="poly2d")
    assert a.to_toml().replace("<arrays>", str(rec)) == b.to_toml()


def test_row_selection_and_inversion_as_the_cli(tmp_path):
    rec = DEV_NULL / "recording.csv"
    sc = quadsun.Scenario.load(HORYU4)
    cal_file = tmp_path / "c.toml"
    cli("calibrate", HORYU4, "--recording", rec, "--algorithm", "poly2d", "--split",
        "even-odd:alpha_y_deg", "--out", cal_file)
    cal = quadsun.calibrate(sc, str(rec), algorithm="poly2d", split="even-odd:alpha_y_deg")
    assert cal.to_toml() == cal_file.read_text()
    stats = json.loads(cli("process", cal_file, rec, "--where", "abs(alpha_x_deg) < 4",
                           "--split", "even-odd:alpha_y_deg", "--out", tmp_path / "p.csv").stdout)
    p = cal.process_recording(str(rec), where="abs(alpha_x_deg) < 4", split="even-odd:alpha_y_deg")
    assert p.stats == stats
    assert p.stats["samples"] < 1681 / 2


def test_errormap_equals_the_cli(tmp_path):
    out = tmp_path / "map.h5"
    stats = json.loads(cli("errormap", HORYU4, "--algorithm", "poly_gap", "--out", out, "--png",
                           "none").stdout)
    h = read_h5(out)
    m = quadsun.errormap(quadsun.Scenario.load(HORYU4), algorithm="poly_gap")
    for k in ("alpha_x", "alpha_y", "error", "estimate_alpha_x", "estimate_alpha_y", "flags",
              "status"):
        assert np.array_equal(m[k], h[k], equal_nan=True), k
    assert np.array_equal(m["fine"], h["fine"].astype(bool))
    assert m.stats == stats
    assert m.grid_shape == (61, 61)
    assert m.calibration.to_toml() == h["calibration_toml"].decode()


@pytest.mark.parametrize("threads", [2, 8])
def test_threads_without_numpy_imported_first_do_not_deadlock(threads):
    # A fresh interpreter that imports quadsun before numpy, then calls it from 2 or 8 threads at
    # once (it hung in __cxa_guard_acquire before numpy's set-up moved to the import).
    code = ("import sys, threading; sys.path.insert(0, %r); import quadsun\n"
            "s = quadsun.Scenario.load(%r)\n"
            "out = {}\n"
            "def run(i): out[i] = quadsun.errormap(s).stats\n"
            "ts = [threading.Thread(target=run, args=(i,)) for i in range(%d)]\n"
            "[t.start() for t in ts]; [t.join() for t in ts]\n"
            "assert all(out[i] == out[0] for i in out) and len(out) == %d; print('ok')\n") % (
        str(Path(quadsun.__file__).parent.parent), str(HORYU4), threads, threads)
    r = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=120,
                       cwd="/")
    assert r.returncode == 0 and r.stdout.strip() == "ok", r.stderr


def test_errormap_limits_are_named_as_python_spells_them():
    # The CLI and the module share the error map's policy; the message names the keyword
    # arguments, not the CLI's options.
    with pytest.raises(quadsun.Error) as e:
        quadsun.errormap(quadsun.Scenario.load(HORYU4), radius=-1)
    assert str(e.value) == "radius and threshold must be > 0"


def test_diagnose_returns_the_report_json_of_the_cli(tmp_path):
    cli("diagnose", DEV_NULL / "nominal.toml", DEV_NULL / "recording.csv", "--report",
        tmp_path / "d")
    report = json.loads((tmp_path / "d" / "report.json").read_text())
    nominal = quadsun.Scenario.load(str(DEV_NULL / "nominal.toml"))
    d = quadsun.diagnose(nominal, str(DEV_NULL / "recording.csv"), report=str(tmp_path / "py"))
    assert d.to_dict() == report and d.verdict == report["verdict"]
    assert (tmp_path / "py" / "report.md").read_text() == (tmp_path / "d" / "report.md").read_text()
    assert d.fitted_toml == (tmp_path / "d" / "fitted.toml").read_text().split("\n", 1)[1]
    # Without a report directory: the same, but no figures were drawn.
    bare = quadsun.diagnose(nominal, str(DEV_NULL / "recording.csv"))
    assert bare.report["figures"] == {}
    assert {k: v for k, v in bare.report.items() if k != "figures"} == \
        {k: v for k, v in report.items() if k != "figures"}


@pytest.mark.parametrize("what,builtin,call,cli_args", [
    ("scenario with an unknown key", KeyError,
     lambda: quadsun.Scenario.load(str(SRC / "tests/bad_inputs/scen_unknown_key.toml")),
     ["simulate", SRC / "tests/bad_inputs/scen_unknown_key.toml", "--out", "/tmp/never.h5"]),
    ("recording with a missing column", ValueError,
     lambda: quadsun.calibrate(quadsun.Scenario.load(HORYU4),
                               str(SRC / "tests/bad_inputs/rec_missing_column.csv")),
     ["calibrate", HORYU4, "--recording", SRC / "tests/bad_inputs/rec_missing_column.csv",
      "--out", "/tmp/never.toml"]),
    ("--invert without a reference", ValueError,
     lambda: quadsun.calibrate(quadsun.Scenario.load(HORYU4), str(DEV_NULL / "recording.csv"),
                               invert=True),
     ["calibrate", HORYU4, "--recording", DEV_NULL / "recording.csv", "--invert", "--out",
      "/tmp/never.toml"]),
    ("a where naming no column", ValueError,
     lambda: quadsun.calibrate(quadsun.Scenario.load(HORYU4), str(DEV_NULL / "recording.csv"),
                               where="alpah_x_deg < 2"),
     ["calibrate", HORYU4, "--recording", DEV_NULL / "recording.csv", "--where",
      "alpah_x_deg < 2", "--out", "/tmp/never.toml"]),
])
def test_bad_input_raises_the_clis_message(what, builtin, call, cli_args):
    r = cli(*cli_args, check=False)
    assert r.returncode == 2, what
    message = r.stderr.strip().removeprefix("quadsun: error: ")
    with pytest.raises(quadsun.Error) as e:
        call()
    # The CLI's message with its option names as the Python parameters are named.
    for option, parameter in (("--invert", "invert"), ("--reference-V", "reference_V"),
                              ("--where", "where")):
        message = message.replace(option, parameter)
    assert str(e.value) == message, what
    assert "--" not in str(e.value), what
    assert isinstance(e.value, builtin), what


def test_bad_values_raise_and_leave_the_scenario_as_it_was():
    sc = quadsun.Scenario.load(HORYU4)
    before = sc.to_toml()
    with pytest.raises(quadsun.Error, match=r"set\('sensor.height_mm', -1.0\): must be finite "
                                            r"and > 0"):
        sc.set("sensor.height_mm", -1.0)
    assert sc.to_toml() == before
    with pytest.raises(quadsun.Error, match="sun row 1: not a unit vector"):
        sc.simulate(np.array([[0, 0, 1.0], [0, 0, 2.0]]))
    with pytest.raises(quadsun.Error, match=r"signals: expected shape \(n, 4\) or \(4,\)"):
        quadsun.calibrate(sc, algorithm="poly").process(np.zeros((3, 3)))
    with pytest.raises(quadsun.Error, match="spot 1: centre not finite"):
        quadsun.areas(np.array([0.0, np.nan]), 0.0, 1.0)


def test_the_gil_is_released_during_the_work():
    sc = quadsun.Scenario.load(HORYU4)
    sc.set("attitudes.alpha_x_deg.n", 1001).set("attitudes.alpha_y_deg.n", 1001)
    started, done = threading.Event(), threading.Event()

    def work():
        started.set()
        sc.simulate(areas=False)
        done.set()

    t = threading.Thread(target=work)
    t.start()
    started.wait()
    t0, spins = time.perf_counter(), 0
    while not done.is_set():
        spins += 1
    busy = time.perf_counter() - t0
    t.join()
    # The main thread ran all along the call (held GIL: it would not run until the call returned).
    assert busy > 0.02 and spins > 10000, (busy, spins)


def test_the_example_runs(tmp_path):
    env = dict(os.environ, MPLBACKEND="Agg")
    r = subprocess.run([sys.executable, str(SRC / "examples" / "error_map.py"), str(tmp_path)],
                       capture_output=True, text=True, env=env)
    assert r.returncode == 0, r.stderr
    png = tmp_path / "error_map.png"
    assert png.stat().st_size > 10000
    assert "mean error over the fine FOV" in r.stdout


# --- what numpy code passes (issue 23) ---------------------------------------------------------

def test_calibrate_accepts_simulates_own_output():
    s = quadsun.Scenario.load(HORYU4,
                              ["attitudes.alpha_x_deg.n=21", "attitudes.alpha_y_deg.n=21"])
    out = s.simulate()
    from_dict = quadsun.calibrate(s, out)
    assert from_dict.algorithm == "poly"
    # the same as from its two essential arrays alone
    alone = quadsun.calibrate(s, {"sun": out["sun"], "signals": out["signals"]})
    assert from_dict.to_toml() == alone.to_toml()


def test_set_accepts_numpy_scalars_and_arrays():
    s = quadsun.Scenario.load(HORYU4)
    s.set("attitudes.alpha_x_deg.n", np.int64(7)).set("sensor.height_mm", np.float32(6.5))
    s.set("effects.gain_mismatch.enabled", np.bool_(True))
    s.set("effects.gain_mismatch.gains", np.array([1.0, 1.01, 0.99, 1.0], dtype=np.float32))
    text = s.to_toml()
    assert "n = 7" in text and "height_mm = 6.5" in text
    assert s.simulate()["signals"].shape[0] == 7 * 61


def test_process_takes_one_sample_and_refuses_non_finite_signals():
    s = quadsun.Scenario.load(HORYU4,
                              ["attitudes.alpha_x_deg.n=21", "attitudes.alpha_y_deg.n=21"])
    cal = quadsun.calibrate(s)
    sig = s.simulate()["signals"]
    k = len(sig) // 2  # the boresight: inside the fine field
    many = cal.process(sig[k - 1:k + 2])
    one = cal.process(sig[k])
    assert np.ndim(one["alpha_x"]) == 0 and one["sun"].shape == (3,)
    assert np.isfinite(one["alpha_x"]) and one["alpha_x"] == many["alpha_x"][1]
    bad = sig[:3].copy()
    bad[1, 2] = np.nan
    with pytest.raises(quadsun.Error, match="signals row 1 column 2: not finite"):
        cal.process(bad)
