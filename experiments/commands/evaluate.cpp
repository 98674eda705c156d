#include "experiments/commands/commands.h"
namespace swarmtune::cli {
void add_evaluate(CLI::App& app) { app.add_subcommand("evaluate", "fitness of one genotype (being written)"); }
}
