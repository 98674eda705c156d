# The Python module `swarmtune` (pybind11, module.cpp), built for Debian's /usr/bin/python3, where
# Debian's python3-numpy and python3-optuna install (the python3 first on PATH may be another
# interpreter). Import it with PYTHONPATH=<build>/experiments/python.
option(SWARMTUNE_PYTHON "Build the Python module (pybind11) when pybind11 is found" ON)
set(SWARMTUNE_PYTHON_EXECUTABLE /usr/bin/python3 CACHE FILEPATH
  "The interpreter the Python module is built for (and its tests run under)")
if(NOT SWARMTUNE_PYTHON)
  return()
endif()
# Deliberately not in the sanitizer and fuzzer builds: an instrumented extension cannot be loaded
# into an uninstrumented python3 without preloading the sanitizer runtime, and CPython's own
# allocations would then be reported. The module adds no engine code of its own (argument checks
# and conversions around the evaluator and simulator, which those builds test directly).
if(SWARMTUNE_SANITIZERS OR SWARMTUNE_FUZZ)
  message(STATUS "swarmtune: Python module not built under sanitizers/fuzzing (see experiments/python/CMakeLists.txt)")
  return()
endif()

set(Python_EXECUTABLE ${SWARMTUNE_PYTHON_EXECUTABLE})
set(PYBIND11_FINDPYTHON ON)
find_package(Python 3 COMPONENTS Interpreter Development.Module)
if(Python_FOUND)
  find_package(pybind11 2.6 CONFIG)
endif()
if(NOT Python_FOUND OR NOT pybind11_FOUND)
  message(STATUS "swarmtune: no pybind11 or Python development files for ${SWARMTUNE_PYTHON_EXECUTABLE}: "
    "the Python module is not built (experiments/install-deps.sh installs pybind11-dev)")
  return()
endif()

# A shared object needs position-independent code from the static libraries it links. Debian's
# compilers build PIE already, so -fPIC costs nothing more once interposition is ruled out
# (-fno-semantic-interposition keeps calls within a library inlinable).
foreach(lib swarmtune_sim swarmtune_model swarmtune_fitness swarmtune_ga)
  set_property(TARGET ${lib} PROPERTY POSITION_INDEPENDENT_CODE ON)
  target_compile_options(${lib} PRIVATE -fno-semantic-interposition)
endforeach()

pybind11_add_module(swarmtune_python MODULE NO_EXTRAS
  module.cpp
  ${PROJECT_SOURCE_DIR}/experiments/commands/common.cpp   # evaluate --json's report, the engine table
  ${PROJECT_SOURCE_DIR}/experiments/commands/objective_flags.cpp   # a space file's reader (command_space)
)
set_target_properties(swarmtune_python PROPERTIES OUTPUT_NAME swarmtune)
target_include_directories(swarmtune_python PRIVATE ${PROJECT_SOURCE_DIR})
target_link_libraries(swarmtune_python PRIVATE swarmtune::sim swarmtune::model swarmtune::fitness
  swarmtune::ga CLI11::CLI11 nlohmann_json::nlohmann_json fmt::fmt TBB::tbb tomlplusplus::tomlplusplus)
swarmtune_defaults(swarmtune_python)
target_compile_definitions(swarmtune_python PRIVATE SWARMTUNE_VERSION="${PROJECT_VERSION}" TOML_HEADER_ONLY=0)
# `cmake --install` puts the module and its type stubs where Debian's /usr/bin/python3 looks under
# the prefix: PREFIX/lib/python3.X/dist-packages is on its sys.path for /usr/local (its default
# scheme) and for /usr; for any other prefix, add that folder to PYTHONPATH.
set(SWARMTUNE_PYTHON_INSTALL_DIR "lib/python${Python_VERSION_MAJOR}.${Python_VERSION_MINOR}/dist-packages" CACHE STRING
  "Where cmake --install puts the Python module, relative to the prefix")
# The module's run path (Open MPI's library folder) is the same built and installed, so that the
# install copies it as it is (CMake cannot rewrite the linker's run path of this one in place).
set_target_properties(swarmtune_python PROPERTIES BUILD_WITH_INSTALL_RPATH ON INSTALL_RPATH_USE_LINK_PATH ON)
install(TARGETS swarmtune_python LIBRARY DESTINATION ${SWARMTUNE_PYTHON_INSTALL_DIR})
install(FILES swarmtune.pyi DESTINATION ${SWARMTUNE_PYTHON_INSTALL_DIR})
message(STATUS "swarmtune: Python module for ${Python_EXECUTABLE} (${Python_VERSION}), installed into "
  "PREFIX/${SWARMTUNE_PYTHON_INSTALL_DIR}")
