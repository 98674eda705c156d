// Fuzzes the scenario parser and validate(): any TOML text either gives a scenario or one
// std::invalid_argument; a valid scenario's resolved TOML must parse back to the same TOML.
#include <cstddef>
#include <cstdint>
#include <cstdlib>
#include <stdexcept>
#include <string_view>

#include "sim/scenario.h"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string_view text(reinterpret_cast<const char*>(data), size);
  try {
    const swarmtune::sim::Scenario s = swarmtune::sim::parse_scenario(text, "fuzz.toml");
    const std::string resolved = swarmtune::sim::scenario_to_toml(s);
    if (swarmtune::sim::scenario_to_toml(swarmtune::sim::parse_scenario(resolved, "resolved.toml")) != resolved)
      std::abort();  // the written form must read back as itself
  } catch (const std::invalid_argument&) {
  }
  return 0;
}
