"""The package around the extension: its version, the type stubs naming exactly the extension's
public names with the same parameters (in order, as the extension's own signatures give them),
py.typed beside them, and paths accepted as any os.PathLike."""
import ast
import inspect
import os
import pathlib
import re
from pathlib import Path

import quadsun
from quadsun import _quadsun

SOURCE = Path(__file__).resolve().parents[2]
STUB = Path(quadsun.__file__).parent / "_quadsun.pyi"


def stub_tree():
    return ast.parse(STUB.read_text())


def runtime_params(obj):
    """Parameter names from a pybind11 docstring's first line: name(a: T, b: T = v) -> R."""
    first = (obj.__doc__ or "").strip().splitlines()[0]
    inside = first[first.index("(") + 1: first.rindex(")")]
    names = [p.split(":")[0].strip() for p in re.split(r",\s*(?![^\[]*\])", inside) if p.strip()]
    return [n for n in names if n not in ("self",)]


def stub_params(fn):
    return [a.arg for a in fn.args.args if a.arg != "self"]


def test_version_is_the_projects():
    text = (SOURCE / "CMakeLists.txt").read_text()
    assert re.search(r"project\(quadsun VERSION ([0-9.]+)", text).group(1) == quadsun.__version__


def test_py_typed_and_stubs_ship_with_the_package():
    assert (STUB.parent / "py.typed").exists()
    assert STUB.exists()


def test_stubs_name_every_public_name_of_the_extension():
    tree = stub_tree()
    stubbed = set()
    for node in tree.body:
        if isinstance(node, (ast.FunctionDef, ast.ClassDef)):
            stubbed.add(node.name)
        elif isinstance(node, ast.AnnAssign):
            stubbed.add(node.target.id)
    public = {n for n in dir(_quadsun) if not n.startswith("_")} | {"__version__"}
    assert stubbed - {"_Path", "_Array"} == public


def test_stub_signatures_match_the_extensions():
    checked = 0
    for node in stub_tree().body:
        if isinstance(node, ast.FunctionDef):
            assert stub_params(node) == runtime_params(getattr(_quadsun, node.name)), node.name
            checked += 1
        if isinstance(node, ast.ClassDef) and node.name != "Error":
            cls = getattr(_quadsun, node.name)
            for f in node.body:
                if isinstance(f, ast.FunctionDef) and not any(
                        isinstance(d, ast.Name) and d.id == "property" for d in f.decorator_list):
                    assert stub_params(f) == runtime_params(getattr(cls, f.name)), (
                        f"{node.name}.{f.name}")
                    checked += 1
    assert checked >= 10


def test_paths_may_be_path_like():
    scenario = SOURCE / "scenarios" / "horyu4.toml"

    class Custom(os.PathLike):
        def __fspath__(self):
            return str(scenario)

    for p in (pathlib.Path(scenario), Custom(), str(scenario)):
        assert quadsun.Scenario.load(p).name == "horyu4"


def test_public_names_belong_to_the_package():
    assert quadsun.Scenario.__module__ == "quadsun"
    assert quadsun.Error.__module__ == "quadsun"
    assert inspect.getmodule(quadsun.Scenario) is quadsun
