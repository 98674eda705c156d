add_executable(sim_bench sim_bench.cpp)
target_link_libraries(sim_bench PRIVATE swarmtune::sim benchmark::benchmark)
swarmtune_defaults(sim_bench)
