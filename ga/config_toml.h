#pragma once
// The GA's reader over a TOML table its caller has parsed already ([ga] and [[parameters]] of a
// run's config.toml or a program's space file), so that each input file is parsed once.

#include <string>
#include <string_view>

#include <toml++/toml.h>

#include "ga/config.h"

namespace swarmtune::ga {

// A settings file's text as a TOML table; a syntax error is one std::invalid_argument naming
// `source` (the file).
toml::table parse_toml_table(std::string_view toml_text, const std::string& source);

// As parse_ga_config, over `root`; other tables of it are left to the caller.
GaConfig ga_config_from_table(const toml::table& root, const std::string& source, bool program_names = false);

}  // namespace swarmtune::ga
