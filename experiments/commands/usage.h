#pragma once
// What the command line says when the words themselves are wrong: an unknown command or option
// named with the nearest valid one ("did you mean"), `help [COMMAND...]`, and the exit codes.

#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include <CLI/CLI.hpp>

#include "sim/io.h"

namespace swarmtune::cli {

// Exit codes, listed in `swarmtune --help` and the README.
inline constexpr int kExitOk = 0;
inline constexpr int kExitError = 2;          // bad input, a failed run: one "swarmtune: error:" line
inline constexpr int kExitInterrupted = 130;  // Ctrl-C: the run is checkpointed, --resume continues
inline constexpr const char* kExitCodesHelp =
    "Exit codes: 0 success; 2 error (bad command, flag, value or file, or a failed run: one line "
    "\"swarmtune: error: ...\"); 130 stopped by Ctrl-C (SIGINT) after a checkpoint; 143 stopped by "
    "SIGTERM. `swarmtune help COMMAND` shows a command's flags.";

// The edit distance and the nearest name of a typo, shared with the input files' refusals
// (sim/io.h).
using sim::edit_distance;
using sim::nearest;

// The first word of argv (after the program) that names no command or option of `app`, as the
// message to print: "unknown command 'simulat' (did you mean simulate?); commands: ...", or
// "evaluate: unknown option --rh (did you mean --rho?)". nullopt when every word is known.
std::optional<std::string> unknown_word(CLI::App& app, const std::vector<std::string>& args);

// `help [COMMAND...]`: the help text of the app or the named (sub)command; throws
// std::invalid_argument for an unknown name, with a suggestion.
std::string help_text(CLI::App& app, const std::vector<std::string>& names);

}  // namespace swarmtune::cli
