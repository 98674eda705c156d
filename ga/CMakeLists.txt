# The GA and optimisers land here (issue 4, issue 5).
add_library(swarmtune_ga INTERFACE)
add_library(swarmtune::ga ALIAS swarmtune_ga)
target_link_libraries(swarmtune_ga INTERFACE swarmtune::fitness)
