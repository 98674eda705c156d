# libFuzzer harnesses (results/RELIABILITY.md), built with -DSWARMTUNE_FUZZ=ON and clang. Each reads one input
# format the tools accept from users or from disk; anything but the documented exception
# (std::invalid_argument / std::runtime_error with a message) — a crash, a sanitizer report, a
# foreign exception — is a finding. Seed inputs are in fuzz/corpus/<name>/; .ci/run runs each for
# a bounded time (fuzz/run.sh).
function(swarmtune_fuzzer name source)
  add_executable(${name} ${source})
  target_link_libraries(${name} PRIVATE swarmtune::sim swarmtune::fitness swarmtune::ga)
  swarmtune_defaults(${name})
  target_link_options(${name} PRIVATE -fsanitize=fuzzer)
endfunction()

swarmtune_fuzzer(fuzz_scenario scenario_fuzz.cpp)
swarmtune_fuzzer(fuzz_protocol protocol_fuzz.cpp)
swarmtune_fuzzer(fuzz_checkpoint checkpoint_fuzz.cpp)
swarmtune_fuzzer(fuzz_landscape landscape_fuzz.cpp)
swarmtune_fuzzer(fuzz_table table_fuzz.cpp)
target_link_libraries(fuzz_table PRIVATE swarmtune::paper)
swarmtune_fuzzer(fuzz_shard shard_fuzz.cpp)
target_link_libraries(fuzz_shard PRIVATE swarmtune::paper)
add_custom_target(fuzzers DEPENDS fuzz_scenario fuzz_protocol fuzz_checkpoint fuzz_landscape fuzz_table fuzz_shard)
