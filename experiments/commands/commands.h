#pragma once
// One function per subcommand: each adds itself to the app and runs from its callback.
// A command throws on bad input; main() turns the exception into one line and exit code 2.

#include <CLI/CLI.hpp>

namespace swarmtune::cli {

void add_simulate(CLI::App& app);
void add_calibrate(CLI::App& app);
void add_capacity(CLI::App& app);
void add_evaluate(CLI::App& app);
void add_evolve(CLI::App& app);
void add_model(CLI::App& app);
void add_refine(CLI::App& app);
void add_landscape(CLI::App& app);
void add_compare(CLI::App& app);
void add_experiment(CLI::App& app);
void add_fit_sim(CLI::App& app);
void add_report(CLI::App& app);
void add_irace(CLI::App& app);  // irace-runner and irace-setup
void add_parameters(CLI::App& app);

}  // namespace swarmtune::cli
