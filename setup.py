"""pip's route to the quadsun package (pyproject.toml names this file's setuptools as the build
backend and holds the metadata): CMake builds the extension quadsun._quadsun (the same target
as the CMake build, python/CMakeLists.txt) and setuptools packages it with python/quadsun/.

    pip install --no-build-isolation .                  # into the environment
    pip install --no-build-isolation --target DIR .     # into a folder (then PYTHONPATH=DIR)

QUADSUN_CMAKE_BUILD_DIR=build reuses an existing CMake build tree (configured for the same
Python) instead of configuring a fresh one under build/setuptools/.
"""
import os
import re
import shutil
import subprocess
import sys
from pathlib import Path

from setuptools import Extension, setup
from setuptools.command.build_ext import build_ext

ROOT = Path(__file__).resolve().parent
VERSION = re.search(
    r"project\(quadsun VERSION ([0-9.]+)", (ROOT / "CMakeLists.txt").read_text()
).group(1)


class CMakeBuild(build_ext):
    def build_extension(self, ext):
        out = Path(self.get_ext_fullpath(ext.name)).resolve()
        given = os.environ.get("QUADSUN_CMAKE_BUILD_DIR")
        build = Path(given).resolve() if given else ROOT / "build" / "setuptools" / "cmake"
        if not (build / "CMakeCache.txt").exists():
            subprocess.check_call(
                ["cmake", "-S", str(ROOT), "-B", str(build), "-DCMAKE_BUILD_TYPE=Release",
                 "-DQUADSUN_BUILD_TESTS=OFF", "-DQUADSUN_BUILD_BENCH=OFF",
                 f"-DPython_EXECUTABLE={sys.executable}"])
        subprocess.check_call(
            ["cmake", "--build", str(build), "--target", "quadsun_python",
             "-j", str(os.cpu_count() or 2)])
        suffix = out.name[len("_quadsun"):]
        built = build / "python" / "quadsun" / ("_quadsun" + suffix)
        if not built.exists():
            sys.exit(f"setup.py: {built} was not built (a build tree for another Python?)")
        out.parent.mkdir(parents=True, exist_ok=True)
        shutil.copyfile(built, out)
        # The shipped scenarios as package data (quadsun.scenario(name)), from the one copy in
        # the repository's scenarios/ (not duplicated under python/).
        shutil.copytree(ROOT / "scenarios", out.parent / "scenarios", dirs_exist_ok=True)


# The metadata is pyproject.toml's ([project]); the version, dynamic there, is CMake's project
# version, and the build is CMake's (CMakeBuild above).
setup(
    version=VERSION,
    packages=["quadsun"],
    package_dir={"": "python"},
    package_data={"quadsun": ["py.typed"]},
    ext_modules=[Extension("quadsun._quadsun", sources=[])],
    cmdclass={"build_ext": CMakeBuild},
    options={"build": {"build_base": "build/setuptools"}, "egg_info": {"egg_base": "build"}},
    zip_safe=False,
)
