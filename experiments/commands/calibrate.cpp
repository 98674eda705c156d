#include "experiments/commands/commands.h"
namespace swarmtune::cli {
void add_calibrate(CLI::App& app) { app.add_subcommand("calibrate", "density calibration (being written)"); }
}
