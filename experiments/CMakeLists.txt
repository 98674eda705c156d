# Statistics and the early-stopping run behind `swarmtune experiment` (tested on their own).
add_library(swarmtune_analysis
  analysis/stats.cpp
  analysis/run.cpp
)
add_library(swarmtune::analysis ALIAS swarmtune_analysis)
target_include_directories(swarmtune_analysis PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(swarmtune_analysis PUBLIC swarmtune::sim)
swarmtune_defaults(swarmtune_analysis)

# The paper's experiments (figures, Table 1, the target size) as a library: the command line,
# the Python module and the MPI backend call the same functions.
add_library(swarmtune_paper
  paper/runs.cpp
  paper/point_trials.cpp
  paper/figures.cpp
  paper/target_size.cpp
  paper/calibration.cpp
)
add_library(swarmtune::paper ALIAS swarmtune_paper)
target_link_libraries(swarmtune_paper PUBLIC swarmtune::analysis swarmtune::sim swarmtune::fitness swarmtune::model
  nlohmann_json::nlohmann_json fmt::fmt TBB::tbb PRIVATE tomlplusplus::tomlplusplus)
target_compile_definitions(swarmtune_paper PRIVATE TOML_HEADER_ONLY=0)
swarmtune_defaults(swarmtune_paper)

add_executable(swarmtune
  main.cpp
  commands/simulate.cpp
  commands/calibrate.cpp
  commands/capacity.cpp
  commands/scenario_flags.cpp
  commands/evaluate.cpp
  commands/common.cpp
  commands/usage.cpp
  commands/data_dir.cpp
  commands/evolve.cpp
  commands/model.cpp
  commands/optimiser_flags.cpp
  commands/objective_flags.cpp
  commands/refine.cpp
  commands/landscape.cpp
  commands/landscape_shard.cpp
  commands/compare.cpp
  commands/experiment.cpp
  commands/fit_sim.cpp
  commands/report.cpp
  commands/parameters.cpp
)
target_link_libraries(swarmtune PRIVATE swarmtune::sim swarmtune::fitness swarmtune::ga
  CLI11::CLI11 nlohmann_json::nlohmann_json fmt::fmt TBB::tbb)
swarmtune_defaults(swarmtune)
# The shipped run files, scenarios, protocols and plotting scripts: found next to an installed
# binary (PREFIX/share/swarmtune), else in the source tree it was built from
# (commands/data_dir.cpp).
include(GNUInstallDirs)
target_compile_definitions(swarmtune PRIVATE SWARMTUNE_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
  SWARMTUNE_INSTALL_DATADIR="${CMAKE_INSTALL_DATADIR}")
install(TARGETS swarmtune RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
install(DIRECTORY runs scenarios protocols DESTINATION ${CMAKE_INSTALL_DATADIR}/swarmtune)
# experiment --targets derived reads the committed target size.
install(FILES ${PROJECT_SOURCE_DIR}/results/target-size/summary.json DESTINATION ${CMAKE_INSTALL_DATADIR}/swarmtune/target-size)
install(FILES plot_calibration.py plot_compare.py plot_evolution.py plot_experiments.py plot_fig1.py plot_landscape.py report.py
  DESTINATION ${CMAKE_INSTALL_DATADIR}/swarmtune)
target_link_libraries(swarmtune PRIVATE swarmtune::model)
target_link_libraries(swarmtune PRIVATE swarmtune::analysis swarmtune::paper tomlplusplus::tomlplusplus)
target_compile_definitions(swarmtune PRIVATE TOML_HEADER_ONLY=0)
# irace's target runner and scenario writer (experiments/irace/README.md).
target_sources(swarmtune PRIVATE commands/irace.cpp)
add_subdirectory(python)
