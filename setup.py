"""Builds volsample._core with CMake for pip (pyproject.toml has the metadata).

Only the module's target is built (Release, no tests or benchmarks), for the
interpreter pip runs in, in build-pip/ (not build/, the CMake build of
scripts/build.sh). Environment: CMAKE_BUILD_PARALLEL_LEVEL (jobs, default all
cores), VOLSAMPLE_CMAKE_ARGS (extra configure arguments).
"""

import os
import pathlib
import shlex
import shutil
import subprocess
import sys

from setuptools import Extension, setup
from setuptools.command.build_ext import build_ext

ROOT = pathlib.Path(__file__).resolve().parent
BUILD = ROOT / "build-pip"


class CMakeExtension(Extension):
    def __init__(self, name):
        super().__init__(name, sources=[])


class CMakeBuild(build_ext):
    def build_extension(self, ext):
        target = pathlib.Path(self.get_ext_fullpath(ext.name)).resolve()
        cmake_dir = BUILD / "cmake"
        configure = [
            "cmake", "-S", str(ROOT), "-B", str(cmake_dir),
            "-DCMAKE_BUILD_TYPE=Release",
            "-DVOLSAMPLE_BUILD_TESTS=OFF",
            "-DVOLSAMPLE_BUILD_BENCH=OFF",
            "-DVOLSAMPLE_BUILD_PYTHON=ON",
            f"-DPython3_EXECUTABLE={sys.executable}",
            *shlex.split(os.environ.get("VOLSAMPLE_CMAKE_ARGS", "")),
        ]
        jobs = os.environ.get("CMAKE_BUILD_PARALLEL_LEVEL", str(os.cpu_count() or 1))
        subprocess.check_call(configure)
        subprocess.check_call(["cmake", "--build", str(cmake_dir), "--target", "volsample_python",
                               "-j", jobs])
        built = cmake_dir / "python" / "volsample" / target.name
        if not built.exists():
            sys.exit(f"setup.py: CMake did not produce {built} (is the module suffix "
                     f"{target.name} that of {sys.executable}?)")
        target.parent.mkdir(parents=True, exist_ok=True)
        shutil.copyfile(built, target)
        # The modules, loaded by _core for the first .vdb (OpenVDB) and the first
        # mesh file that is not OFF (assimp), go beside it.
        for module in (built.parent / "libvolsample_vdb.so",
                       built.parent / "libvolsample_assimp.so"):
            if not module.exists():
                sys.exit(f"setup.py: CMake did not produce {module}")
            shutil.copyfile(module, target.parent / module.name)


setup(
    ext_modules=[CMakeExtension("volsample._core")],
    cmdclass={"build_ext": CMakeBuild},
    options={"build": {"build_base": str(BUILD / "setuptools")}},
)
