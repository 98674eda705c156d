// Fuzzes the protocol parser (which runs every variant through the scenario parser): a protocol
// or one std::invalid_argument; a valid protocol's TOML must parse back to the same TOML.
#include <cstddef>
#include <cstdint>
#include <cstdlib>
#include <stdexcept>
#include <string_view>

#include "fitness/protocol.h"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string_view text(reinterpret_cast<const char*>(data), size);
  try {
    const swarmtune::fitness::Protocol p = swarmtune::fitness::parse_protocol(text, "fuzz.toml");
    swarmtune::fitness::validate(p);
    const std::string resolved = swarmtune::fitness::protocol_to_toml(p);
    if (swarmtune::fitness::protocol_to_toml(swarmtune::fitness::parse_protocol(resolved, "resolved.toml")) != resolved)
      std::abort();
    if (swarmtune::fitness::total_trials(p) < 1) std::abort();
  } catch (const std::invalid_argument&) {
  }
  return 0;
}
