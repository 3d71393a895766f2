"""Builds the safeform extension (_safeform) with the project's CMake for `pip install .`.

Everything else about the package is in pyproject.toml. The build needs what scripts/install-deps
installs (a C++20 compiler, CMake, Eigen, fmt, yaml-cpp, tinyxml2, pybind11-dev, ...).
"""

from __future__ import annotations

import os
import shutil
import subprocess
import sys
from pathlib import Path

from setuptools import Extension, setup
from setuptools.command.build_ext import build_ext

ROOT = Path(__file__).resolve().parent


class CMakeBuild(build_ext):
    """Configures the library with only the Python package, builds _safeform, copies it in."""

    def build_extension(self, ext: Extension) -> None:
        build = Path(self.build_temp).resolve() / "cmake"
        configure = [
            "cmake", "-S", str(ROOT), "-B", str(build), "-G", "Ninja",
            "-DCMAKE_BUILD_TYPE=Release",
            "-DSAFEFORM_BUILD_PYTHON=ON", "-DSAFEFORM_BUILD_TESTS=OFF",
            "-DSAFEFORM_BUILD_APPS=OFF", "-DSAFEFORM_BUILD_BENCHMARKS=OFF",
            f"-DPython_EXECUTABLE={sys.executable}",
        ]
        subprocess.run(configure, check=True)
        jobs = str(os.cpu_count() or 1)
        subprocess.run(["cmake", "--build", str(build), "--target", "_safeform", "-j", jobs],
                       check=True)
        built = next((build / "python" / "safeform").glob("_safeform*.so"))
        target = Path(self.get_ext_fullpath(ext.name))
        target.parent.mkdir(parents=True, exist_ok=True)
        shutil.copyfile(built, target)


setup(ext_modules=[Extension("safeform._safeform", sources=[])], cmdclass={"build_ext": CMakeBuild})
