# The mean-field model of equation 2 (issue 6) lands here.
add_library(swarmtune_model INTERFACE)
add_library(swarmtune::model ALIAS swarmtune_model)
target_link_libraries(swarmtune_model INTERFACE swarmtune::sim)
