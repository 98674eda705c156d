add_executable(swarmtune
  main.cpp
  commands/simulate.cpp
  commands/calibrate.cpp
  commands/scenario_flags.cpp
  commands/evaluate.cpp
  commands/common.cpp
  commands/evolve.cpp
  commands/model.cpp
)
target_link_libraries(swarmtune PRIVATE swarmtune::sim swarmtune::fitness swarmtune::ga
  CLI11::CLI11 nlohmann_json::nlohmann_json fmt::fmt TBB::tbb)
swarmtune_defaults(swarmtune)
# The binary knows where the shipped scenarios and protocols live in the source tree.
target_compile_definitions(swarmtune PRIVATE SWARMTUNE_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
target_link_libraries(swarmtune PRIVATE swarmtune::model)
