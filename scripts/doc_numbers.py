#!/usr/bin/env python3
"""The numbers in README.md and docs/*.md that the code gives, kept between markers
<!--n:NAME-->VALUE<!--/n--> (invisible in the rendered page).

  scripts/doc_numbers.py [--build DIR]          rewrites every marked number from the code
  scripts/doc_numbers.py --check [--build DIR]  exit 1, naming each file, line and number that is
                                                not what the code gives (CI runs it)

NAME is one of GENERATORS below; DIR (default build/) is a configured build (for ctest -N)."""
import argparse
import pathlib
import re
import subprocess
import sys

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


def long_tests(build):
    """Tests labelled "long" (tests/CMakeLists.txt), which the sanitized suite leaves out."""
    return tests(build, "-L", "long")


GENERATORS = {"bad_input_cases": bad_input_cases, "tests": tests, "long_tests": long_tests}
MARK = re.compile(r"<!--n:(\w+)-->(.*?)<!--/n-->")


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--check", action="store_true")
    ap.add_argument("--build", default=str(ROOT / "build"))
    a = ap.parse_args()
    values, stale = {}, []
    for path in [ROOT / "README.md", *sorted((ROOT / "docs").glob("*.md"))]:
        text = path.read_text()
        out = []
        for no, line in enumerate(text.split("\n"), 1):
            def put(m):
                name = m.group(1)
                if name not in GENERATORS:
                    sys.exit(f"doc_numbers: {path.relative_to(ROOT)}:{no}: unknown number '{name}'"
                             f" (known: {', '.join(GENERATORS)})")
                if name not in values:
                    values[name] = GENERATORS[name](a.build)
                if m.group(2) != values[name]:
                    stale.append(f"{path.relative_to(ROOT)}:{no}: {name} is {m.group(2)}, "
                                 f"the code gives {values[name]}")
                return f"<!--n:{name}-->{values[name]}<!--/n-->"
            out.append(MARK.sub(put, line))
        if not a.check:
            new = "\n".join(out)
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
