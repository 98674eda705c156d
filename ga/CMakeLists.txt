# The generational GA and the optimisers behind ga/optimiser.h, one family per file in
# optimisers/ (ga/optimisers/family.h).
add_library(swarmtune_ga
  genotype.cpp
  space.cpp
  config.cpp
  breed.cpp
  generational.cpp
  objective.cpp
  run.cpp
  run_folder.cpp
  held_out_stage.cpp
  progress.cpp
  optimiser.cpp
  ask_tell.cpp
  run_log.cpp
  optimisers/families.cpp
  optimisers/ga.cpp
  optimisers/nlopt.cpp
  optimisers/pagmo.cpp
  optimisers/irace.cpp
  optimisers/driver.cpp
  optimisers/optuna.cpp
  optimisers/chain.cpp
  statistics.cpp
  landscape.cpp
  irace.cpp
  journal.cpp
  command_objective.cpp
)
add_library(swarmtune::ga ALIAS swarmtune_ga)
target_link_libraries(swarmtune_ga PUBLIC swarmtune::fitness
  PRIVATE tomlplusplus::tomlplusplus fmt::fmt nlohmann_json::nlohmann_json NLopt::nlopt Pagmo::pagmo)
target_compile_definitions(swarmtune_ga PRIVATE TOML_HEADER_ONLY=0)
swarmtune_defaults(swarmtune_ga)
