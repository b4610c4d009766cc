"""The two install routes of docs/python.md, each into a fresh folder, then `import quadsun` from
there in a Python started outside the source tree: `cmake --install` into a prefix (the CLI, the
package, the scenarios, the docs) and `pip install --no-build-isolation --target` (offline, with
Debian's pip and setuptools). Both reuse this build tree's compiled targets (QUADSUN_BUILD_DIR),
so they test the install rules and the packaging, not a second compilation."""
import os
import subprocess
import sys
from pathlib import Path

import pytest

SOURCE = Path(__file__).resolve().parents[2]
BUILD = Path(os.environ.get("QUADSUN_BUILD_DIR", SOURCE / "build"))

PROBE = """
import sys, quadsun
print(quadsun.__file__)
print(quadsun.__version__)
s = quadsun.Scenario.load(sys.argv[1], ["attitudes.alpha_x_deg.n=5", "attitudes.alpha_y_deg.n=5"])
print(s.simulate()["signals"].shape)
# The shipped scenarios, found from this folder (outside the source tree) by name.
names = quadsun.scenarios()
assert {"horyu4", "psd_foresail1", "diagnosis/thermal_orbit"} <= set(names), names
t = quadsun.scenario("diagnosis/thermal_orbit")  # names a CSV beside it, shipped with it
print(t.simulate()["signals"].shape[1])
"""


def probe(pythonpath, scenario, cwd):
    env = {k: v for k, v in os.environ.items() if k != "PYTHONPATH"}
    env["PYTHONPATH"] = str(pythonpath)
    out = subprocess.run([sys.executable, "-c", PROBE, str(scenario)], cwd=cwd, env=env,
                         capture_output=True, text=True, timeout=120)
    assert out.returncode == 0, out.stderr
    return out.stdout.split("\n")


def version():
    for line in (SOURCE / "CMakeLists.txt").read_text().splitlines():
        if line.startswith("project(quadsun VERSION"):
            return line.split()[2]
    raise AssertionError("no project version in CMakeLists.txt")


def test_cmake_install_into_a_prefix(tmp_path):
    prefix = tmp_path / "prefix"
    subprocess.run(["cmake", "--install", str(BUILD), "--prefix", str(prefix)], check=True,
                   capture_output=True, timeout=120)
    cli = prefix / "bin" / "quadsun"
    scenario = prefix / "share" / "quadsun" / "scenarios" / "horyu4.toml"
    assert (prefix / "share" / "doc" / "quadsun" / "python.md").exists()
    assert (prefix / "lib/python3/dist-packages/quadsun/py.typed").exists()
    assert (prefix / "lib/python3/dist-packages/quadsun/_api.py").exists()
    run = subprocess.run([str(cli), "simulate", str(scenario), "--set",
                          "attitudes.alpha_x_deg.n=3", "--set", "attitudes.alpha_y_deg.n=3",
                          "--out", str(tmp_path / "x.csv")], cwd=tmp_path,
                         capture_output=True, text=True, timeout=60)
    assert run.returncode == 0, run.stderr
    lines = probe(prefix / "lib/python3/dist-packages", scenario, tmp_path)
    assert lines[0].startswith(str(prefix)), lines
    assert lines[1] == version()
    assert lines[2] == "(25, 4)"
    assert lines[3] == "4"
    # The command line names a shipped scenario from any folder, its own default included.
    run = subprocess.run([str(cli), "simulate", "horyu4", "--set", "attitudes.alpha_x_deg.n=3",
                          "--set", "attitudes.alpha_y_deg.n=3", "--out", str(tmp_path / "y.csv")],
                         cwd=tmp_path, capture_output=True, text=True, timeout=60)
    assert run.returncode == 0, run.stderr
    run = subprocess.run([str(cli), "reproduce", "--grid", "31"], cwd=tmp_path,
                         capture_output=True, text=True, timeout=300)
    assert run.returncode == 0, run.stderr
    run = subprocess.run([str(cli), "simulate", "no_such_scenario", "--out",
                          str(tmp_path / "z.csv")], cwd=tmp_path, capture_output=True, text=True,
                         timeout=60)
    assert run.returncode == 2 and "no_such_scenario: cannot open file" in run.stderr, run.stderr
    assert not (tmp_path / "z.csv").exists()


def test_pip_install_into_a_target_folder(tmp_path):
    target = tmp_path / "site"
    env = dict(os.environ, QUADSUN_CMAKE_BUILD_DIR=str(BUILD))
    run = subprocess.run(
        [sys.executable, "-m", "pip", "install", "--no-build-isolation", "--no-index",
         "--no-deps", "--disable-pip-version-check", "--target", str(target), str(SOURCE)],
        env=env, capture_output=True, text=True, timeout=600)
    assert run.returncode == 0, run.stdout + run.stderr
    assert (target / "quadsun" / "py.typed").exists()
    lines = probe(target, SOURCE / "scenarios" / "horyu4.toml", tmp_path)
    assert lines[0].startswith(str(target)), lines
    assert lines[1] == version()
    assert lines[2] == "(25, 4)"
    assert lines[3] == "4"
    # pyproject.toml's metadata (PEP 621), as pip recorded it.
    meta = next(target.glob("quadsun-*.dist-info")) / "METADATA"
    text = meta.read_text()
    for field in ("Name: quadsun", f"Version: {version()}", "Requires-Python: >=3.11",
                  "Requires-Dist: numpy", "Provides-Extra: xarray"):
        assert field in text, (field, text[:2000])
