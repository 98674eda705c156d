#pragma once
// --objective-command and its flags, shared by evolve, refine and compare: any program as the
// objective (ga/command_objective.h) in place of the simulator, over the space of --space
// FILE.toml (its [[parameters]], named as the program takes them, and nothing else).

#include <string>

#include <CLI/CLI.hpp>
#include <nlohmann/json.hpp>

#include "experiments/commands/common.h"
#include "ga/command_objective.h"
#include "ga/config.h"
#include "ga/run.h"

namespace swarmtune::cli {

struct ObjectiveFlags {
  std::string command;  // "" = the simulator
  std::string space;    // a TOML file with [[parameters]] (and [ga] settings); required with a program
  int trials = 1;
  double timeout = 600.0;
  // --minimize / --maximize: which way the program's value is better (ga::Direction); neither
  // given: the --space file's [ga] direction, else maximize.
  bool minimize = false, maximize = false;
  bool given() const { return !command.empty(); }
};

void add_objective_flags(CLI::App& command, ObjectiveFlags& flags);
// With --objective-command: refuses a protocol file, --trials or an engine named alongside, and
// checks the flags; needs --space unless `space_required` is false (a resume, whose stored run
// has its space); without it, refuses --space and the --objective-* flags. An empty
// --objective-command or --space is refused, never read as not given.
void check_objective_flags(const ObjectiveFlags& flags, const ProtocolFlags& protocol, const CLI::App& command,
                           bool space_required = true);
// The program's space of --space: its [[parameters]] (any names, at least one), nothing forced on
// it; a table or key other than [ga] and [[parameters]] is refused naming it. --minimize or
// --maximize overrides the file's [ga] direction.
ga::GaConfig command_space(const ObjectiveFlags& flags);
// command_space, with what else the file's one parse says: whether its [ga] sets
// held_out_trials itself (a program run's held-out size follows its budget otherwise).
struct SpaceFile {
  ga::GaConfig space;
  bool sets_held_out_trials = false;
};
SpaceFile read_space_file(const ObjectiveFlags& flags);
// --minimize or --maximize, when one is given, sets config.direction (the flag overrides a file).
void apply_direction_flags(const ObjectiveFlags& flags, ga::GaConfig& config);
// The program's objective on `purpose`'s stream of master seed `seed`, `trials` runs per
// evaluation; under mpirun its runs go out over the ranks (distributor()).
ga::Objective program_objective(const ga::ProgramObjective& program, std::uint64_t seed, int threads,
                                sim::Stream purpose, int trials);
// The same for the program of --objective-command.
ga::Objective program_objective(const ObjectiveFlags& flags, std::uint64_t seed, int threads, sim::Stream purpose,
                                int trials);
// What a resume must find the same (with `direction`, the run's resolved direction, recorded
// only when minimize so that a maximised run's record is what it was).
nlohmann::json objective_settings(const ObjectiveFlags& flags, ga::Direction direction = ga::Direction::maximize);

}  // namespace swarmtune::cli
