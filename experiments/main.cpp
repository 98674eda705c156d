// swarmtune: tune swarm controller parameters with a GA over a fast e-puck simulator.

#include <exception>
#include <iostream>
#include <string>
#include <vector>

#include <CLI/CLI.hpp>

#include "experiments/commands/commands.h"
#include "experiments/commands/common.h"
#include "experiments/commands/usage.h"
#include "experiments/paper/point_trials.h"
#include "fitness/cluster.h"

int main(int argc, char** argv) {
  namespace cli = swarmtune::cli;
  CLI::App app{
      "swarmtune: genetic-algorithm tuning of a self-organised resource-discrimination swarm "
      "(Campo et al., PLoS ONE 2011)"};
  app.require_subcommand(1);
  app.set_version_flag("-V,--version", "swarmtune 0.1");
  app.footer(cli::kExitCodesHelp);
  cli::add_simulate(app);
  cli::add_calibrate(app);
  cli::add_capacity(app);
  cli::add_evaluate(app);
  cli::add_model(app);
  cli::add_evolve(app);
  cli::add_refine(app);
  cli::add_landscape(app);
  cli::add_compare(app);
  cli::add_experiment(app);
  cli::add_fit_sim(app);
  cli::add_report(app);
  cli::add_irace(app);
  cli::add_parameters(app);
  app.add_subcommand("help", "help [COMMAND...]: a command's flags (swarmtune help evolve)")->allow_extras();

  const std::vector<std::string> args(argv + 1, argv + argc);
  const auto error = [](const std::string& message) {
    std::cerr << "swarmtune: error: " << message << "\n";
    return cli::kExitError;
  };
  try {
    // Under mpirun: ranks other than 0 only run the simulations (or a program's runs) that rank 0
    // hands out; rank 0 runs
    // the command (fitness/cluster.h). Without mpirun this is one process, as always.
    swarmtune::fitness::Cluster cluster(argc, argv);
    if (cluster.is_worker()) {
      // A figure point's trials are all in the text rank 0 sent (experiments/paper/point_trials.h).
      const auto point_jobs = [](const std::string& text, auto&&...) {
        return swarmtune::paper::point_trial_jobs(text);
      };
      return cluster.serve(cli::make_engine, {{swarmtune::fitness::kProgramJobs, cli::program_jobs},
                                              {swarmtune::fitness::kPointJobs, point_jobs}});
    }
    cli::use_distributor(cluster.distributor());
    if (!args.empty() && args[0] == "help") {
      std::cout << cli::help_text(app, {args.begin() + 1, args.end()});
      return cli::kExitOk;
    }
    // Unknown words first: CLI11 would report a missing required flag before a misspelt one.
    if (const auto unknown = cli::unknown_word(app, args)) return error(*unknown);
    app.parse(argc, argv);
  } catch (const CLI::RuntimeError& e) {  // a command's own exit code (130: interrupted)
    return e.get_exit_code();
  } catch (const CLI::ParseError& e) {
    if (e.get_exit_code() == 0) return app.exit(e);  // --help, --version
    std::string where;
    for (const CLI::App* sub = app.get_subcommands().empty() ? nullptr : app.get_subcommands().front(); sub;
         sub = sub->get_subcommands().empty() ? nullptr : sub->get_subcommands().front())
      where += " " + sub->get_name();
    return error(std::string(e.what()) + " (swarmtune help" + where + " lists the flags)");
  } catch (const std::exception& e) {
    return error(e.what());
  }
  return cli::kExitOk;
}
