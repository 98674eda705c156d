#include <stdexcept>
#include "experiments/commands/commands.h"
namespace swarmtune::cli {
void add_simulate(CLI::App& app) { app.add_subcommand("simulate", "run one simulation (being written)"); }
}
