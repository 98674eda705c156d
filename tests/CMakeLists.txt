include(GoogleTest)

function(swarmtune_test name)
  add_executable(${name} ${ARGN})
  target_link_libraries(${name} PRIVATE swarmtune::sim swarmtune::fitness swarmtune::ga
    GTest::gtest GTest::gtest_main)
  swarmtune_defaults(${name})
  target_compile_definitions(${name} PRIVATE SWARMTUNE_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
    SWARMTUNE_BINARY="$<TARGET_FILE:swarmtune>")
  gtest_discover_tests(${name} DISCOVERY_TIMEOUT 60)
endfunction()

swarmtune_test(sim_tests
  sim/world_test.cpp
  sim/sensors_test.cpp
  sim/controller_test.cpp
  sim/scenario_test.cpp
  sim/capacity_test.cpp
  sim/limits_test.cpp
  sim/io_test.cpp
  sim/golden_test.cpp
  sim/shared_test.cpp
  sim/readings_test.cpp
  sim/settings_test.cpp
)
target_link_libraries(sim_tests PRIVATE GTest::gmock)  # HasSubstr on error messages
# Only sim and fitness: the arrows point one way, so these build without ga/.
add_executable(fitness_tests
  fitness/choice_test.cpp
  fitness/fitness_test.cpp
  fitness/protocol_test.cpp
  fitness/evaluator_test.cpp
  fitness/target_size_test.cpp
  fitness/wire_test.cpp
)
target_link_libraries(fitness_tests PRIVATE swarmtune::sim swarmtune::fitness
  GTest::gtest GTest::gtest_main)
swarmtune_defaults(fitness_tests)
target_compile_definitions(fitness_tests PRIVATE SWARMTUNE_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
gtest_discover_tests(fitness_tests DISCOVERY_TIMEOUT 60)
swarmtune_test(ga_tests
  ga/breed_test.cpp
  ga/config_test.cpp
  ga/run_test.cpp
  ga/evaluator_run_test.cpp
  ga/checkpoint_test.cpp
  ga/space_test.cpp
  ga/ask_tell_test.cpp   # threads: run under ThreadSanitizer by .ci/run with the rest of ga_tests
)
target_link_libraries(ga_tests PRIVATE GTest::gmock)
swarmtune_test(evolve_cli_tests ga/evolve_cli_test.cpp)
add_dependencies(evolve_cli_tests swarmtune)
# The declared parameter space (docs/parameters.md): a declared 3-parameter space through evolve, refine, compare and landscape.
swarmtune_test(space_cli_tests ga/space_cli_test.cpp)
add_dependencies(space_cli_tests swarmtune)
target_link_libraries(space_cli_tests PRIVATE GTest::gmock nlohmann_json::nlohmann_json)
# The optimiser interface, NLopt, landscape grid and statistics on test functions; irace behind
# it (skipped, saying why, without R's irace).
swarmtune_test(optimiser_tests
  ga/optimiser_test.cpp
  ga/irace_optimiser_test.cpp
  ga/optuna_optimiser_test.cpp
  ga/command_objective_test.cpp
  ga/statistics_test.cpp
)
target_link_libraries(optimiser_tests PRIVATE GTest::gmock)
# Golden outputs: today's files for a fixed seed, against tests/fixtures/golden/ (main's bytes).
swarmtune_test(golden_tests golden_test.cpp)
add_dependencies(golden_tests swarmtune)
target_link_libraries(golden_tests PRIVATE nlohmann_json::nlohmann_json)
swarmtune_test(problem_cli_tests ga/problem_cli_test.cpp)
add_dependencies(problem_cli_tests swarmtune)
target_link_libraries(problem_cli_tests PRIVATE GTest::gmock nlohmann_json::nlohmann_json)

swarmtune_test(direction_cli_tests ga/direction_cli_test.cpp)
add_dependencies(direction_cli_tests swarmtune)
target_link_libraries(direction_cli_tests PRIVATE GTest::gmock nlohmann_json::nlohmann_json)

swarmtune_test(warm_start_cli_tests ga/warm_start_cli_test.cpp)
add_dependencies(warm_start_cli_tests swarmtune)
target_link_libraries(warm_start_cli_tests PRIVATE GTest::gmock nlohmann_json::nlohmann_json)

swarmtune_test(optimiser_cli_tests ga/optimiser_cli_test.cpp)
add_dependencies(optimiser_cli_tests swarmtune)
target_link_libraries(optimiser_cli_tests PRIVATE GTest::gmock)
swarmtune_test(model_tests
  model/model_test.cpp
  model/ode_test.cpp
  model/fixed_points_test.cpp
  model/ssa_test.cpp
  model/engine_test.cpp
  model/figure1_test.cpp
  model/model_cli_test.cpp
)
target_link_libraries(model_tests PRIVATE swarmtune::model)
swarmtune_test(cli_tests cli_test.cpp)
add_dependencies(cli_tests swarmtune)
target_link_libraries(cli_tests PRIVATE GTest::gmock)

if(SWARMTUNE_BENCHMARKS)
  add_subdirectory(bench)
endif()

# swarmtune experiment: statistics and the early-stopping run (unit), every --quick end to end.
swarmtune_test(experiments_tests
  experiments/stats_test.cpp
  experiments/run_test.cpp
  experiments/paper_test.cpp
  experiments/calibration_test.cpp
  experiments_test.cpp
)
add_dependencies(experiments_tests swarmtune)
target_link_libraries(experiments_tests PRIVATE swarmtune::analysis swarmtune::paper GTest::gmock nlohmann_json::nlohmann_json)

# The MPI backend end to end under mpirun (fitness/cluster.h), when the build has it.
if(MPI_CXX_FOUND AND MPIEXEC_EXECUTABLE)
  swarmtune_test(mpi_cli_tests mpi_cli_test.cpp)
  add_dependencies(mpi_cli_tests swarmtune)
  target_link_libraries(mpi_cli_tests PRIVATE GTest::gmock)
  target_compile_definitions(mpi_cli_tests PRIVATE SWARMTUNE_MPIRUN="${MPIEXEC_EXECUTABLE}")
  # The backend at the library level: rank 0 runs the tests, the other ranks serve (own main).
  add_executable(cluster_tests fitness/cluster_test.cpp)
  target_link_libraries(cluster_tests PRIVATE swarmtune::sim swarmtune::fitness GTest::gtest)
  swarmtune_defaults(cluster_tests)
  add_test(NAME mpi_cluster_tests COMMAND ${MPIEXEC_EXECUTABLE} --allow-run-as-root --oversubscribe
    --mca btl self,vader --mca btl_vader_single_copy_mechanism none --bind-to none -np 3
    $<TARGET_FILE:cluster_tests>)
  set_tests_properties(mpi_cluster_tests PROPERTIES TIMEOUT 120)
endif()
swarmtune_test(landscape_shard_tests landscape_shard_test.cpp)
add_dependencies(landscape_shard_tests swarmtune)
target_link_libraries(landscape_shard_tests PRIVATE GTest::gmock)
# The HTML replay in a real browser (headless Chromium; experiments/install-deps.sh installs it).
# Skipped, saying why, only when no chromium is found.
find_program(SWARMTUNE_CHROMIUM NAMES chromium chromium-browser)
find_package(Python3 REQUIRED COMPONENTS Interpreter)
add_test(NAME replay_browser_test
  COMMAND Python3::Interpreter ${CMAKE_CURRENT_SOURCE_DIR}/replay_browser_test.py
    $<TARGET_FILE:swarmtune> "$<$<BOOL:${SWARMTUNE_CHROMIUM}>:${SWARMTUNE_CHROMIUM}>"
    ${CMAKE_CURRENT_BINARY_DIR}/replay_browser_test)
set_tests_properties(replay_browser_test PROPERTIES SKIP_RETURN_CODE 77 TIMEOUT 300)
# Hostile names (issue 40): simulate's SVG parsed as XML and its HTML, and report's pages, in headless
# Chromium: the text stays text. Run by /usr/bin/python3 (report.py needs python3-plotly); skipped,
# saying why, only when no chromium is found.
add_test(NAME page_escaping_test
  COMMAND /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/page_escaping_test.py
    $<TARGET_FILE:swarmtune> "$<$<BOOL:${SWARMTUNE_CHROMIUM}>:${SWARMTUNE_CHROMIUM}>"
    ${CMAKE_CURRENT_BINARY_DIR}/page_escaping_test)
set_tests_properties(page_escaping_test PROPERTIES SKIP_RETURN_CODE 77 TIMEOUT 300)

# cmake --install, then the installed binary runs an experiment from its own share/swarmtune/.
add_test(NAME install_test
  COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/install_test.sh ${PROJECT_BINARY_DIR} ${CMAKE_CURRENT_BINARY_DIR}/install_test)
set_tests_properties(install_test PROPERTIES TIMEOUT 120)
# Hardening (results/RELIABILITY.md): the first round's cases end to end.
swarmtune_test(refusals_cli_tests refusals_cli_test.cpp)
add_dependencies(refusals_cli_tests swarmtune)
target_link_libraries(refusals_cli_tests PRIVATE GTest::gmock)
# Hardening, second round (results/RELIABILITY.md §7): no lost result, no hang, no silent nonsense, end to end.
swarmtune_test(run_safety_cli_tests run_safety_cli_test.cpp)
add_dependencies(run_safety_cli_tests swarmtune)
target_link_libraries(run_safety_cli_tests PRIVATE GTest::gmock)

# irace (experiments/irace/README.md): its target-runner contract and irace-setup; a tiny irace run (skipped, saying why,
# without R's irace); the Python module against the CLI, and the Optuna driver (skipped without
# Optuna). The Python tests exist only where the module is built (not under the sanitizers).
swarmtune_test(irace_cli_tests irace_cli_test.cpp)
add_dependencies(irace_cli_tests swarmtune)
target_link_libraries(irace_cli_tests PRIVATE GTest::gmock nlohmann_json::nlohmann_json)
add_test(NAME irace_run_test
  COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/irace_run_test.sh $<TARGET_FILE:swarmtune>
    ${PROJECT_SOURCE_DIR} ${CMAKE_CURRENT_BINARY_DIR}/irace_run_test)
set_tests_properties(irace_run_test PROPERTIES SKIP_RETURN_CODE 77 TIMEOUT 300)
# swarmtune report (experiments/report.py) end to end: the pages drawn in headless Chromium. Run by
# /usr/bin/python3, which has Debian's python3-plotly; skipped (77) without it or Chromium.
add_test(NAME report_test COMMAND /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/python/report_test.py)
# experiments/plot_fidelity.py ridge and plot_choice.py, and their options (matplotlib; skipped (77) without it).
# The documents cite files and C++ names that exist (README, CONTRIBUTING, docs/, results/'s two
# summary pages): a rename that leaves a document behind fails here.
add_test(NAME docs_citations_test COMMAND /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/docs_citations_test.py
  ${PROJECT_SOURCE_DIR})
# experiments/calibration_conflicts.py: the committed results/calibration/conflicts.md is what it
# writes from the committed run, and it counts a made-up run right.
add_test(NAME calibration_conflicts_test COMMAND /usr/bin/python3
  ${CMAKE_CURRENT_SOURCE_DIR}/python/calibration_conflicts_test.py ${PROJECT_SOURCE_DIR})
add_test(NAME plot_ridges_test COMMAND /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/python/plot_ridges_test.py)
set_tests_properties(plot_ridges_test PROPERTIES
  ENVIRONMENT "SWARMTUNE_SOURCE_DIR=${PROJECT_SOURCE_DIR}" TIMEOUT 120 SKIP_RETURN_CODE 77)
set_tests_properties(report_test PROPERTIES
  ENVIRONMENT "SWARMTUNE_BINARY=$<TARGET_FILE:swarmtune>;SWARMTUNE_SOURCE_DIR=${PROJECT_SOURCE_DIR}"
  TIMEOUT 300 SKIP_RETURN_CODE 77)
# report.py on a program's runs (evolve, refine, compare over tests/support/mixed_space.toml): its pages
# speak the space's names, nothing of the paper's; --axes, and its refusals. As report_test (its helpers).
add_test(NAME report_program_test COMMAND /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/python/report_program_test.py)
set_tests_properties(report_program_test PROPERTIES
  ENVIRONMENT "SWARMTUNE_BINARY=$<TARGET_FILE:swarmtune>;SWARMTUNE_SOURCE_DIR=${PROJECT_SOURCE_DIR}"
  TIMEOUT 300 SKIP_RETURN_CODE 77)

if(TARGET swarmtune_python)
  set(_swarmtune_python_env "PYTHONPATH=$<TARGET_FILE_DIR:swarmtune_python>"
    "SWARMTUNE_BINARY=$<TARGET_FILE:swarmtune>")
  add_test(NAME python_module_test
    COMMAND ${SWARMTUNE_PYTHON_EXECUTABLE} ${CMAKE_CURRENT_SOURCE_DIR}/python/module_test.py)
  # Every public function with generated values (numpy arrays of every dtype and shape, huge
  # ints, NaN, None, text) in every argument position, in a child process: a crash fails it.
  add_test(NAME python_module_property_test
    COMMAND ${SWARMTUNE_PYTHON_EXECUTABLE} ${CMAKE_CURRENT_SOURCE_DIR}/python/module_property_test.py)
  add_test(NAME optuna_test
    COMMAND ${SWARMTUNE_PYTHON_EXECUTABLE} ${CMAKE_CURRENT_SOURCE_DIR}/python/optuna_test.py
      $<TARGET_FILE:swarmtune> ${PROJECT_SOURCE_DIR} ${CMAKE_CURRENT_BINARY_DIR}/optuna_test)
  # swarmtune.optimize and AskTell on a Python callable over x, y, an integer and a categorical; the
  # run folder drawn by `swarmtune report` (SWARMTUNE_BINARY).
  add_test(NAME python_optimize_test
    COMMAND ${SWARMTUNE_PYTHON_EXECUTABLE} ${CMAKE_CURRENT_SOURCE_DIR}/python/optimize_test.py)
  add_test(NAME compare_join_test
    COMMAND ${SWARMTUNE_PYTHON_EXECUTABLE} ${CMAKE_CURRENT_SOURCE_DIR}/python/compare_join_test.py
      $<TARGET_FILE:swarmtune> ${PROJECT_SOURCE_DIR} ${CMAKE_CURRENT_BINARY_DIR}/compare_join_test)
  add_test(NAME pip_install_test
    COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/pip_install_test.sh ${PROJECT_SOURCE_DIR} ${PROJECT_BINARY_DIR}
      ${CMAKE_CURRENT_BINARY_DIR}/pip_install_test $<TARGET_FILE:swarmtune>)
  set_tests_properties(pip_install_test PROPERTIES TIMEOUT 300 SKIP_RETURN_CODE 77)
  set_tests_properties(python_module_test python_module_property_test python_optimize_test optuna_test
    compare_join_test PROPERTIES
    ENVIRONMENT "${_swarmtune_python_env}" TIMEOUT 300 SKIP_RETURN_CODE 77)
endif()
