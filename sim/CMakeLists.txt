add_library(swarmtune_sim
  io.cpp
  trace.cpp
  scenario.cpp
  settings.cpp
  readings.cpp
  sensors.cpp
  world.cpp
  step.cpp
  calibrate.cpp
  capacity.cpp
  render.cpp
)
add_subdirectory(model)
add_library(swarmtune::sim ALIAS swarmtune_sim)
target_include_directories(swarmtune_sim PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(swarmtune_sim PUBLIC Eigen3::Eigen PRIVATE tomlplusplus::tomlplusplus fmt::fmt ZLIB::ZLIB)
target_compile_definitions(swarmtune_sim PRIVATE TOML_HEADER_ONLY=0)
swarmtune_defaults(swarmtune_sim)
