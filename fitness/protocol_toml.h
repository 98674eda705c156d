#pragma once
// The protocol reader over a TOML table its caller has parsed already: a run's config.toml holds a
// protocol beside the GA's tables ([ga], [[parameters]], [run]), and ga::parse_run_config reads
// the file's one parse for all of them.

#include <string>

#include <toml++/toml.h>

#include "fitness/protocol.h"

namespace swarmtune::fitness {

// As parse_protocol (run_tables false: [ga] and [run] are refused) or parse_run_protocol (true:
// they are left to the caller). `source` names the file in messages.
Protocol protocol_from_table(toml::table root, const std::string& source, bool run_tables);

}  // namespace swarmtune::fitness
