#!/usr/bin/env python3
"""The numbers in README.md and docs/*.md that the code gives, kept between markers
<!--n:NAME-->VALUE<!--/n--> (invisible in the rendered page), and the measured tables, kept
between a line <!--t:NAME--> and a line <!--/t-->.

  scripts/doc_numbers.py [--build DIR]          rewrites every marked number from the code
  scripts/doc_numbers.py --measure [TABLE] [--build DIR]  also runs the benchmarks and rewrites
                                                the tables (or TABLE)
  scripts/doc_numbers.py --check [--build DIR]  exit 1, naming each file, line and number that is
                                                not what the code gives, and each table whose rows
                                                are not the benchmark's cases (CI runs it)

NAME is one of GENERATORS or TABLES below; DIR (default build/) is a configured build (ctest -N,
the benchmark programs). A table's timings are measured, not checked: they vary from run to run
(±15 % on a 2-core VM); --check verifies that its rows are the cases the benchmark has now."""
import argparse
import functools
import json
import os
import pathlib
import platform
import re
import subprocess
import sys
import tempfile

ROOT = pathlib.Path(__file__).resolve().parent.parent


def bad_input_cases(build):
    """Cases of the bad-input corpus: the lines of tests/bad_inputs/cases.txt that are not
    comments or blank (tests/cli/bad_inputs_test.cpp runs each)."""
    lines = (ROOT / "tests/bad_inputs/cases.txt").read_text().splitlines()
    return str(sum(1 for l in lines if l.strip() and not l.lstrip().startswith("#")))


def tests(build, *label):
    """Tests of the suite: ctest -N in the build."""
    out = subprocess.run(["ctest", "--test-dir", str(build), "-N", *label], check=True,
                         capture_output=True, text=True).stdout
    m = re.search(r"Total Tests: (\d+)", out)
    if not m:
        sys.exit(f"doc_numbers: ctest -N in {build} gave no test count")
    return m.group(1)


_REPRODUCED = {}


def reproduced(build):
    """`quadsun reproduce`'s tables (docs/reproduction.md's generated section), run once."""
    if "text" not in _REPRODUCED:
        _REPRODUCED["text"] = subprocess.run([str(pathlib.Path(build) / "quadsun"), "reproduce"],
                                             check=True, capture_output=True, text=True).stdout
    return _REPRODUCED["text"]


def reproduced_field(build, pattern):
    m = re.search(pattern, reproduced(build), re.M)
    if not m:
        sys.exit(f"doc_numbers: quadsun reproduce printed nothing matching {pattern!r}")
    return m.group(1)


def paper_poly_mean_deg(build):
    """The polynomial method's mean error within 5 deg, with noise (result 1)."""
    return reproduced_field(build, r"^\| mean error within 5 deg \|[^|]*\| ([0-9.]+) deg")


def paper_gap_improvement_pct(build):
    """Gap accounting's average improvement over the six designs (result 2)."""
    return reproduced_field(build, r"Average improvement over the six designs: \*\*(\d+) %")


def paper_sat_mean_deg(build, column):
    row = reproduced_field(build, r"^(\| 0\.60 \(headline\).*)$").split("|")
    return row[column].strip().split(" / ")[0]


@functools.lru_cache(maxsize=None)
def program_output(build, program):
    return subprocess.run([str(pathlib.Path(build) / program)], check=True, capture_output=True,
                          text=True).stdout


def test_output(build, program, pattern):
    """The values matching `pattern` in what a test program prints (its figures)."""
    out = program_output(build, program)
    values = [float(v) for v in re.findall(pattern, out, re.M)]
    if not values:
        sys.exit(f"doc_numbers: {program} printed nothing matching {pattern!r}")
    return values


def geometry_max_error(build):
    """The worst area error over the characterisation's regimes, in units of pi r^2."""
    worst = max(test_output(build, "tests/geometry/geometry_characterisation_test",
                            r"^\S.*?\s([0-9.]+e[-+]\d+)\s+[0-9.]+e[-+]\d+$"))
    return f"{worst:.2g}".replace("e-", "e−")


def recordings_max_V(build, recording=None):
    """The worst |quadsun - noisefree| over the independent model's recordings (or over
    `recording`'s) [V]."""
    worst = max(test_output(build, "tests/sim/sim_recordings_test",
                            (re.escape(recording) if recording else r"\w+") +
                            r": max \|quadsun - noisefree\| = ([0-9.e+-]+) V"))
    return f"{worst:.3g}".replace("e-", "e−").replace("e−0", "e−")


@functools.lru_cache(maxsize=None)
def error_map_example(build):
    """The summary line examples/error_map.py prints, as inline code (docs/python.md quotes it)."""
    root = pathlib.Path(__file__).resolve().parents[1]
    with tempfile.TemporaryDirectory() as out:
        run = subprocess.run(["/usr/bin/python3", str(root / "examples" / "error_map.py"), out],
                             check=True, capture_output=True, text=True,
                             env={**os.environ, "PYTHONPATH": str(pathlib.Path(build) / "python"),
                                  "MPLBACKEND": "Agg"})
    lines = [l for l in run.stdout.splitlines() if l.startswith("k_G = ")]
    if not lines:
        sys.exit("doc_numbers: examples/error_map.py printed no 'k_G = ' line")
    return f"`{lines[0]}`"


def long_tests(build):
    """Tests labelled "long" (tests/CMakeLists.txt), which the sanitized suite leaves out."""
    return tests(build, "-L", "long")


GENERATORS = {"bad_input_cases": bad_input_cases, "tests": tests, "long_tests": long_tests,
              "error_map_example": error_map_example,
              "paper_poly_mean_deg": paper_poly_mean_deg,
              "geometry_max_error": geometry_max_error,
              "recordings_max_V": recordings_max_V,
              "paper_gap_improvement_pct": paper_gap_improvement_pct,
              # result 3-4 at U_sat = 0.6 G: the paper's compensation and the gap-aware one
              "paper_sat_paper_deg": lambda b: paper_sat_mean_deg(b, 5),
              "paper_sat_gapaware_deg": lambda b: paper_sat_mean_deg(b, 7)}
GENERATED = ("<!-- BEGIN GENERATED -->\n", "<!-- END GENERATED -->")  # docs/reproduction.md
MARK = re.compile(r"<!--n:(\w+(?::[\w.]+)?)-->(.*?)<!--/n-->")  # NAME or NAME:ARGUMENT
TABLE = re.compile(r"^<!--t:(\w+)-->\n(.*?)^<!--/t-->$", re.S | re.M)


def machine():
    cpu = ""
    try:
        for line in pathlib.Path("/proc/cpuinfo").read_text().splitlines():
            if line.startswith("model name"):
                cpu = line.split(":", 1)[1].strip()
                break
    except OSError:
        pass
    return f"{os.cpu_count()} cores{', ' + cpu if cpu else ''}, {platform.system()}"


def diagnosis_speed_cases(build):
    """The diagnosis benchmark's cases, as the table's first column names them."""
    out = subprocess.run([str(pathlib.Path(build) / "bench/diagnosis_bench"),
                          "--benchmark_list_tests=true", "--benchmark_filter=BM_Diagnose/"],
                         check=True, capture_output=True, text=True).stdout.split()
    return [n.split("/")[1] for n in out if n.startswith("BM_Diagnose/")]


def diagnosis_speed(build):
    """build/bench/diagnosis_bench's cases: medians of 3 runs, and each one's ratio to one forward
    evaluation of 6000 samples measured in the same run."""
    with tempfile.TemporaryDirectory() as tmp:
        out = pathlib.Path(tmp) / "bench.json"
        cmd = [str(pathlib.Path(build) / "bench/diagnosis_bench"),
               "--benchmark_filter=BM_Diagnose/|BM_ForwardModel6000",
               "--benchmark_repetitions=3", "--benchmark_report_aggregates_only=true",
               f"--benchmark_out={out}", "--benchmark_out_format=json"]
        subprocess.run(cmd, check=True, capture_output=True, text=True)
        runs = json.loads(out.read_text())["benchmarks"]
    scale = {"ns": 1e-9, "us": 1e-6, "ms": 1e-3, "s": 1.0}
    med = {r["run_name"]: r for r in runs if r.get("aggregate_name") == "median"}
    ref = med["BM_ForwardModel6000"]
    ref_s = ref["real_time"] * scale[ref["time_unit"]]
    rows = ["| case | | samples | effects named | time | forward evaluations it costs |",
            "|---|---|---|---|---|---|"]
    worst = max((r for n, r in med.items() if n.startswith("BM_Diagnose/")),
                key=lambda r: r["real_time"] * scale[r["time_unit"]])
    for name in sorted((n for n in med if n.startswith("BM_Diagnose/")),
                       key=lambda n: int(n.split("/")[1])):
        r = med[name]
        t = r["real_time"] * scale[r["time_unit"]]
        bold = "**" if r is worst else ""
        rows.append(f"| {name.split('/')[1]} | {r.get('label', '')} | {int(r['samples'])} | "
                    f"{int(r['effects_found'])} | {bold}{t:.2f} s{bold} | {t / ref_s:.0f} |")
    rows.append("")
    rows.append(f"Medians of 3, 2 threads, measured by `scripts/doc_numbers.py --measure` on "
                f"{machine()}; one forward evaluation of 6000 samples took {1e3 * ref_s:.3f} ms "
                f"in the same run.")
    return "\n".join(rows) + "\n"


def telemetry_scale_cases(build):
    out = subprocess.run([str(pathlib.Path(build) / "bench/diagnosis_bench"),
                          "--benchmark_list_tests=true", "--benchmark_filter=TelemetryScale"],
                         check=True, capture_output=True, text=True).stdout.split()
    return [("truthless " if "Truthless" in n else "truth ") + n.split("/")[1] for n in out
            if n.startswith("BM_TelemetryScale")]


def telemetry_scale(build):
    """build/bench/diagnosis_bench --benchmark_filter=TelemetryScale: one run of each size."""
    with tempfile.TemporaryDirectory() as tmp:
        out = pathlib.Path(tmp) / "bench.json"
        subprocess.run([str(pathlib.Path(build) / "bench/diagnosis_bench"),
                        "--benchmark_filter=TelemetryScale", f"--benchmark_out={out}",
                        "--benchmark_out_format=json"], check=True, capture_output=True, text=True)
        runs = json.loads(out.read_text())["benchmarks"]
    rows = ["| case | samples | effects named | time | × the 6000-sample run | peak memory of the "
            "process so far |",
            "|---|---|---|---|---|---|"]
    scale = {"ns": 1e-9, "us": 1e-6, "ms": 1e-3, "s": 1.0}
    base = {}
    for r in runs:
        if r.get("run_type") == "aggregate":
            continue
        kind = "truthless" if "Truthless" in r["run_name"] else "truth"
        n = r["run_name"].split("/")[1]
        t = r["real_time"] * scale[r["time_unit"]]
        if n == "6000":
            base[kind] = t
        ratio = f"{t / base[kind]:.2f}" if kind in base else ""
        rows.append(f"| {kind} {n} | {int(r['samples'])} | {int(r['effects_found'])} | {t:.2f} s | "
                    f"{ratio} | {r['peak_MB']:.0f} MB |")
    rows.append("")
    rows.append(f"One run each, 2 threads, measured by `scripts/doc_numbers.py --measure` on "
                f"{machine()}.")
    return "\n".join(rows) + "\n"


# The README's figures: (what, program, benchmark, unit of an item, reference benchmark or None).
README_SPEED = [
    ("ten piece areas of one spot, batch kernel", "geometry_bench", "BM_DiscPiecesBatch/0",
     "spot", "BM_DiscPiecesScalar/0"),
    ("the same, AVX2 kernel", "geometry_bench", "BM_DiscPiecesBatchAvx2/0", "spot",
     "BM_DiscPiecesScalar/0"),
    ("plain scalar closed form (nine rectangles), the reference", "geometry_bench",
     "BM_DiscPiecesScalar/0", "spot", None),
    ("thick-mask lens spot, closed form", "geometry_bench", "BM_LensPieces/0", "spot",
     "BM_DiscPiecesScalar/0"),
    ("forward-model sweep 1001 × 1001, 2 threads", "sweep_bench", "BM_Sweep/1001/2", "point",
     None),
    ("the same sweep over a pin-cushion PSD (scenarios/psd_horyu4.toml), 2 threads",
     "sweep_bench", "BM_SweepPsd/1001/2", "point", "BM_Sweep/1001/2"),
    ("error map 1001 × 1001 (forward model with noise and ADC, polynomial, angle error, "
     "statistics), 2 threads", "sweep_bench", "BM_ErrorMap/1001/2/1/real_time", "point",
     "BM_Sweep/1001/2"),
    ("the map's per-point kernel, 1 thread", "sweep_bench", "BM_KernelOnly", "point",
     "BM_AreasOnly"),
    ("trade-study inner loop: 32 × 32 designs × 101² attitudes (simulate twice, calibrate, "
     "error map), 2 threads", "sweep_bench", "BM_TradeDesignLoop/32/iterations:1/real_time",
     "design", None),
    ("the forward model of `quadsun simulate`, 2000 × 2000, in-process", "stream_bench",
     "BM_Compute/4000000", "point", None),
    ("`quadsun simulate`, 2000 × 2000 with areas, whole command, default gzip", "stream_bench",
     "BM_Command/gzip/4000000/manual_time", "point", "BM_Compute/4000000"),
    ("the same, `--compression none`", "stream_bench", "BM_Command/none/4000000/manual_time",
     "point", "BM_Compute/4000000"),
    ("`quadsun errormap`, 2000 × 2000, whole command (`--calibration`, `--png none`)",
     "stream_bench", "BM_MapCommand/4000000/manual_time", "point", "BM_MapCompute/4000000"),
]


def bench_medians(build, rows):
    """Median ns per item of each row's benchmark and reference, medians of 3, one run of each
    program (rows: (what, program, benchmark, unit, reference or None))."""
    medians = {}
    for program in dict.fromkeys(p for _, p, *_ in rows):
        names = {b for _, p, b, _, _ in rows if p == program}
        names |= {r for _, p, _, _, r in rows if p == program and r}
        filt = "|".join(sorted("^" + re.escape(n) + "$" for n in names))
        with tempfile.TemporaryDirectory() as tmp:
            out = pathlib.Path(tmp) / "bench.json"
            subprocess.run([str(pathlib.Path(build) / "bench" / program),
                            f"--benchmark_filter={filt}", "--benchmark_repetitions=3",
                            "--benchmark_report_aggregates_only=true",
                            f"--benchmark_out={out}", "--benchmark_out_format=json"],
                           check=True, capture_output=True, text=True)
            for r in json.loads(out.read_text())["benchmarks"]:
                if r.get("aggregate_name") == "median" and r.get("items_per_second"):
                    medians[(program, r["run_name"])] = 1e9 / r["items_per_second"]
    return medians


def bench_table(build, rows, with_command=True):
    """A table of benchmark medians, each with its ratio to its reference in the same run."""
    medians = bench_medians(build, rows)
    head = "| what | median of 3 | × the reference |" + (" command |" if with_command else "")
    out = [head, "|---|---|---|" + ("---|" if with_command else "")]
    for what, program, bench, unit, ref in rows:
        ns = medians[(program, bench)]
        fig = f"{ns:.3g} ns per {unit}" if ns < 1e6 else f"{ns / 1e6:.3g} ms per {unit}"
        ratio = f"{ns / medians[(program, ref)]:.2g} (`{ref}`)" if ref else "reference"
        line = f"| {what} | {fig} | {ratio} |"
        if with_command:
            line += f" `build/bench/{program} --benchmark_filter='{bench}'` |"
        out.append(line)
    out.append("")
    out.append(f"Measured by `scripts/doc_numbers.py --measure` on {machine()}.")
    return "\n".join(out) + "\n"


# docs/geometry.md's kernels, against the plain scalar closed form.
GEOMETRY_SPEED = [
    ("batch kernel, AVX-512 + libmvec acos (geometry/disc_area_batch.h), uniform over ±15°",
     "geometry_bench", "BM_DiscPiecesBatch/0", "spot", "BM_DiscPiecesScalar/0"),
    ("the same, spot inside one element (regime 1)", "geometry_bench", "BM_DiscPiecesBatch/1",
     "spot", "BM_DiscPiecesScalar/0"),
    ("the same, spot on the outer edge (regime 3)", "geometry_bench", "BM_DiscPiecesBatch/3",
     "spot", "BM_DiscPiecesScalar/0"),
    ("batch kernel, AVX2 (4 lanes, libmvec's AVX2 acos)", "geometry_bench",
     "BM_DiscPiecesBatchAvx2/0", "spot", "BM_DiscPiecesScalar/0"),
    ("closed form, shared corners, one spot (DiscPieces)", "geometry_bench", "BM_DiscPieces/0",
     "spot", "BM_DiscPiecesScalar/0"),
    ("plain scalar: nine independent rectangles (DiscPiecesScalar)", "geometry_bench",
     "BM_DiscPiecesScalar/0", "spot", None),
    ("lens closed form (LensPieces, centres 0.01 mm apart)", "geometry_bench", "BM_LensPieces/0",
     "spot", "BM_DiscPiecesScalar/0"),
    ("arc-polygon engine on the same lenses (ArcEngine)", "geometry_bench", "BM_ArcEngine/0",
     "spot", "BM_LensPieces/0"),
    ("CGAL oracle", "geometry_bench", "BM_CgalOracle/0/min_time:0.500", "spot",
     "BM_DiscPiecesScalar/0"),
]
# docs/output.md: `quadsun simulate` whole, against the forward model alone.
STREAM_COMMAND = [
    ("forward model alone (BM_Compute)", "stream_bench", "BM_Compute/4000000", "point", None),
    ("`--compression none`", "stream_bench", "BM_Command/none/4000000/manual_time", "point",
     "BM_Compute/4000000"),
    ("`--compression none --precision float32`", "stream_bench",
     "BM_Command/none_float32/4000000/manual_time", "point", "BM_Compute/4000000"),
    ("`gzip` (default)", "stream_bench", "BM_Command/gzip/4000000/manual_time", "point",
     "BM_Compute/4000000"),
    ("`gzip --precision float32`", "stream_bench", "BM_Command/gzip_float32/4000000/manual_time",
     "point", "BM_Compute/4000000"),
]

# docs/diagnosis_truthless.md: the truthless fit as one Ceres problem against variable projection.
JOINT_SPEED = [
    ("`Fit` by variable projection, with its covariance, 6000 samples", "joint_bench",
     "BM_VarPro/6000/real_time", "fit", None),
    ("the joint problem alone (`SolveJointly`), 6000 samples", "joint_bench",
     "BM_Joint/6000/real_time", "fit", "BM_VarPro/6000/real_time"),
    ("`Fit` started by the joint solve (`kJointFirst`), 6000 samples",
     "joint_bench", "BM_Fit/6000/real_time", "fit", "BM_VarPro/6000/real_time"),
    ("`Fit` by variable projection, with its covariance, 60 000 samples", "joint_bench",
     "BM_VarPro/60000/real_time", "fit", None),
    ("the joint problem alone (`SolveJointly`), 60 000 samples", "joint_bench",
     "BM_Joint/60000/real_time", "fit", "BM_VarPro/60000/real_time"),
    ("`Fit` started by the joint solve (`kJointFirst`), 60 000 samples",
     "joint_bench", "BM_Fit/60000/real_time", "fit", "BM_VarPro/60000/real_time"),
]


def diagnosis_results(build):
    """scripts/diagnosis_table.sh: every library effect concealed, then diagnosed."""
    return subprocess.run([str(ROOT / "scripts/diagnosis_table.sh"), str(build)], check=True,
                          capture_output=True, text=True).stdout


def diagnosis_results_cases(build):
    out = subprocess.run([str(ROOT / "scripts/diagnosis_table.sh"), str(build)], check=True,
                         capture_output=True, text=True, env={**os.environ, "LIST": "1"}).stdout
    return [l for l in out.splitlines() if l]


def rows_cases(rows):
    return lambda build: [what for what, *_ in rows]


def table_cases(text):
    """The first column of a generated table's rows (the header row and the rule left out)."""
    rows = [l for l in text.splitlines() if l.startswith("|")][1:]
    return [l.split("|")[1].strip() for l in rows if not l.startswith("|---")]


TABLES = {"diagnosis_speed": (diagnosis_speed, diagnosis_speed_cases),
          "telemetry_scale": (telemetry_scale, telemetry_scale_cases),
          "readme_speed": (lambda b: bench_table(b, README_SPEED), rows_cases(README_SPEED)),
          "diagnosis_results": (diagnosis_results, diagnosis_results_cases),
          "geometry_speed": (lambda b: bench_table(b, GEOMETRY_SPEED, False),
                             rows_cases(GEOMETRY_SPEED)),
          "stream_command": (lambda b: bench_table(b, STREAM_COMMAND, False),
                             rows_cases(STREAM_COMMAND)),
          "joint_truthless": (lambda b: bench_table(b, JOINT_SPEED), rows_cases(JOINT_SPEED))}


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--check", action="store_true")
    ap.add_argument("--measure", nargs="?", const="all", default=None, metavar="TABLE",
                    help="run the benchmarks of every table (or of TABLE) and rewrite them")
    ap.add_argument("--build", default=str(ROOT / "build"))
    a = ap.parse_args()
    values, stale = {}, []
    for path in [ROOT / "README.md", *sorted((ROOT / "docs").glob("*.md"))]:
        text = path.read_text()
        out = []
        for no, line in enumerate(text.split("\n"), 1):
            def put(m):
                name = m.group(1)
                base, _, arg = name.partition(":")
                if base not in GENERATORS:
                    sys.exit(f"doc_numbers: {path.relative_to(ROOT)}:{no}: unknown number '{name}'"
                             f" (known: {', '.join(GENERATORS)})")
                if name not in values:
                    values[name] = GENERATORS[base](a.build, *([arg] if arg else []))
                if m.group(2) != values[name]:
                    stale.append(f"{path.relative_to(ROOT)}:{no}: {name} is {m.group(2)}, "
                                 f"the code gives {values[name]}")
                return f"<!--n:{name}-->{values[name]}<!--/n-->"
            out.append(MARK.sub(put, line))
        new = "\n".join(out)

        def table(m):
            name = m.group(1)
            if name not in TABLES:
                sys.exit(f"doc_numbers: {path.relative_to(ROOT)}: unknown table '{name}' "
                         f"(known: {', '.join(TABLES)})")
            measure, cases = TABLES[name]
            if a.check:
                have, want = table_cases(m.group(2)), cases(a.build)
                if have != want:
                    stale.append(f"{path.relative_to(ROOT)}: table {name} has the cases {have}, "
                                 f"the benchmark {want} (scripts/doc_numbers.py --measure)")
                return m.group(0)
            body = measure(a.build) if a.measure in ("all", name) else m.group(2)
            return f"<!--t:{name}-->\n{body}<!--/t-->"
        new = TABLE.sub(table, new)
        if GENERATED[0] in new:  # quadsun reproduce's section, whole
            i = new.index(GENERATED[0]) + len(GENERATED[0])
            j = new.index(GENERATED[1])
            if new[i:j] != reproduced(a.build):
                stale.append(f"{path.relative_to(ROOT)}: the generated section is not what "
                             f"`quadsun reproduce` prints (build/quadsun reproduce --doc "
                             f"{path.relative_to(ROOT)})")
                new = new[:i] + reproduced(a.build) + new[j:]
        if not a.check:
            if new != text:
                path.write_text(new)
    if a.check and stale:
        print("\n".join(stale), file=sys.stderr)
        return 1
    print(f"doc_numbers: {', '.join(f'{k} {v}' for k, v in sorted(values.items()))}"
          f"{' (checked)' if a.check else ''}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
