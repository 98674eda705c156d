# The generational GA (issue 4) and, later, the optimisers behind ga/objective.h (issue 5).
add_library(swarmtune_ga
  genotype.cpp
  config.cpp
  breed.cpp
  generational.cpp
  run.cpp
  progress.cpp
  optimiser.cpp
  nlopt_optimiser.cpp
  statistics.cpp
  landscape.cpp
  irace.cpp
)
add_library(swarmtune::ga ALIAS swarmtune_ga)
target_link_libraries(swarmtune_ga PUBLIC swarmtune::fitness
  PRIVATE tomlplusplus::tomlplusplus fmt::fmt nlohmann_json::nlohmann_json NLopt::nlopt)
target_compile_definitions(swarmtune_ga PRIVATE TOML_HEADER_ONLY=0)
swarmtune_defaults(swarmtune_ga)
