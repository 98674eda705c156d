"""Builds the `swarmtune` Python module with the project's CMake and installs it with its stubs.

    /usr/bin/python3 -m pip install --no-build-isolation .            # Debian's setuptools, nothing downloaded
    SWARMTUNE_BUILD_DIR=build /usr/bin/python3 -m pip install --no-build-isolation .   # reuse a configured build

The extension is CMake's target `swarmtune_python` (experiments/python/CMakeLists.txt), built for
the interpreter running pip, in build-pip/ (configured there the first time; ignored by git) or,
with SWARMTUNE_BUILD_DIR, in an existing build folder, which is only built, never reconfigured.
Its version is the CMake project's (`swarmtune.__version__`, as `swarmtune --version` prints).
"""
import glob
import os
import re
import shutil
import subprocess
import sys

from setuptools import Extension, setup
from setuptools.command.build_ext import build_ext

HERE = os.path.dirname(os.path.abspath(__file__))


def project_version():
    with open(os.path.join(HERE, "CMakeLists.txt"), encoding="utf-8") as f:
        m = re.search(r"project\(swarmtune VERSION ([0-9.]+)", f.read())
    if not m:
        sys.exit("setup.py: CMakeLists.txt names no `project(swarmtune VERSION ...)`")
    return m.group(1)


class CMakeBuild(build_ext):
    def build_extension(self, ext):
        given = os.environ.get("SWARMTUNE_BUILD_DIR")
        build = os.path.abspath(given) if given else os.path.join(HERE, "build-pip")
        if given:
            if not os.path.isfile(os.path.join(build, "CMakeCache.txt")):
                sys.exit(f"setup.py: SWARMTUNE_BUILD_DIR = '{given}' is not a configured CMake build folder")
        else:
            subprocess.run(["cmake", "-S", HERE, "-B", build, "-DCMAKE_BUILD_TYPE=Release",
                            "-DSWARMTUNE_BENCHMARKS=OFF", f"-DSWARMTUNE_PYTHON_EXECUTABLE={sys.executable}"],
                           check=True)
        subprocess.run(["cmake", "--build", build, "--target", "swarmtune_python"], check=True)
        built = glob.glob(os.path.join(build, "experiments", "python", "swarmtune*.so"))
        if len(built) != 1:
            sys.exit(f"setup.py: expected one swarmtune*.so in {build}/experiments/python, found {built} "
                     "(is pybind11-dev installed? experiments/install-deps.sh)")
        target = self.get_ext_fullpath(ext.name)
        os.makedirs(os.path.dirname(target), exist_ok=True)
        shutil.copyfile(built[0], target)
        # The stubs beside the module, as `cmake --install` puts them.
        shutil.copyfile(os.path.join(HERE, "experiments", "python", "swarmtune.pyi"),
                        os.path.join(os.path.dirname(target), "swarmtune.pyi"))


setup(
    version=project_version(),
    packages=[],
    py_modules=[],
    ext_modules=[Extension("swarmtune", sources=[])],
    cmdclass={"build_ext": CMakeBuild},
    options={"build": {"build_base": os.path.join("build-pip", "setuptools")},
             "egg_info": {"egg_base": "build-pip"}},
    zip_safe=False,
)
