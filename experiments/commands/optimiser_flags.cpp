#include "experiments/commands/optimiser_flags.h"

#include <algorithm>

#include "experiments/commands/common.h"

namespace swarmtune::cli {

void add_optimiser_flags(CLI::App& command, OptimiserFlags& flags) {
  command.add_option("--ga-population", flags.ga_population,
                     "GA population for the ga and ga+NAME optimisers (default 16)");
  command.add_option("--ga-fraction", flags.ga_fraction, "ga+NAME: the GA's share of the budget (default 0.5)");
  command.add_option("--step-theta", flags.step_theta, "NLopt initial step in theta (default 0.2)");
  command.add_option("--step-log10-rho,--step-log-rho", flags.step_log_rho,
                     "NLopt initial step in log10 rho (default 2)");
  command.add_option("--xtol-theta", flags.xtol_theta,
                     "NLopt x-resolution in theta; a local run stops (and restarts) below it "
                     "(default 1e-3)");
  command.add_option("--xtol-log10-rho,--xtol-log-rho", flags.xtol_log_rho,
                     "NLopt x-resolution in log10 rho (default 1e-2)");
  command.add_option("--es-population", flags.es_population,
                     "cmaes/xnes: genotypes per generation (default 0 = 4 + 3 ln n, 6 here)");
  command.add_option("--es-sigma0", flags.es_sigma0,
                     "cmaes/xnes: initial step as a fraction of each gene's range (default 0.3)");
  command.add_option("--noise", flags.noise,
                     "NLopt and cmaes/xnes rounds: crn (one round for every evaluation, default) "
                     "or fresh (new trials each NLopt call, each cmaes/xnes generation)");
  command.add_option("--rscript", flags.rscript,
                     "irace: the R interpreter it runs in, a name on PATH or a path (default Rscript)");
  command.add_option("--python", flags.python,
                     "optuna-tpe/optuna-cmaes: the Python 3 that has Optuna, a name on PATH or a path "
                     "(default /usr/bin/python3, Debian's python3-optuna)");
  command.add_flag("--no-restart", flags.no_restart,
                   "do not restart an NLopt algorithm that stops before the budget is spent");
}

nlohmann::json optimiser_settings(const OptimiserFlags& f) {
  return {{"ga_population", f.ga_population}, {"ga_fraction", f.ga_fraction}, {"step_theta", f.step_theta},
          {"step_log_rho", f.step_log_rho},   {"xtol_theta", f.xtol_theta},   {"xtol_log_rho", f.xtol_log_rho},
          {"es_population", f.es_population}, {"es_sigma0", f.es_sigma0},     {"noise", f.noise},
          {"no_restart", f.no_restart}};
}

ga::OptimiserOptions optimiser_options(const OptimiserFlags& flags, const fitness::Protocol& protocol,
                                       const ga::GaConfig& space) {
  check_int_flag("--ga-population", flags.ga_population, 2, 1'000'000);
  check_flag("--ga-fraction", flags.ga_fraction, 0.0, 1.0);
  check_flag_at_least("--step-theta", flags.step_theta, 0.0);
  check_flag_at_least("--step-log10-rho", flags.step_log_rho, 0.0);
  ga::OptimiserOptions o;
  o.ga.bounds = space.bounds;
  o.ga.sigma_theta = space.sigma_theta;
  o.ga.sigma_rho_gene = space.sigma_rho_gene;
  o.ga.rho_encoding = space.rho_encoding;
  o.ga.declared = space.declared;
  o.ga.program_names = space.program_names;
  o.ga.direction = space.direction;  // what every file the run writes shows its values in
  o.ga.population = flags.ga_population;
  o.ga.reevaluate_top = std::min(o.ga.reevaluate_top, o.ga.population);
  o.ga.hall_of_fame = std::min(o.ga.hall_of_fame, o.ga.reevaluate_top);
  o.ga_fraction = flags.ga_fraction;
  o.step_theta = flags.step_theta;
  o.step_log_rho = flags.step_log_rho;
  o.xtol_theta = flags.xtol_theta;
  o.xtol_log_rho = flags.xtol_log_rho;
  o.es_population = flags.es_population;
  o.es_sigma0 = flags.es_sigma0;
  o.rounds = ga::parse_round_policy(flags.noise, "--noise");
  o.restart = !flags.no_restart;
  o.deduplicate = protocol.common_random_numbers;
  o.rscript = flags.rscript;
  o.python = flags.python;
  ga::validate(o);
  return o;
}

}  // namespace swarmtune::cli
