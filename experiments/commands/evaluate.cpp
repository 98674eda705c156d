// swarmtune evaluate: the paper's fitness of one genotype (θ, ρ) on a protocol, with n, s, d, c
// per variant and overall and a 95% confidence interval over trials.

#include <chrono>
#include <iostream>
#include <memory>
#include <stdexcept>
#include <string>
#include <string_view>
#include <vector>

#include <fmt/format.h>
#include <tbb/task_arena.h>

#include "experiments/commands/commands.h"
#include "experiments/commands/common.h"
#include "fitness/evaluator.h"
#include "ga/config.h"
#include "ga/space.h"
#include "sim/scenario.h"

namespace swarmtune::cli {
namespace {

struct EvaluateOptions {
  ProtocolFlags protocol;
  double theta = 0.0;
  double rho = 0.0;
  std::vector<std::string> settings;  // --set KEY=VALUE, further scenario settings
  bool json = false;
};

std::string summary_row(const std::string& name, const fitness::FitnessSummary& f) {
  return fmt::format("{:<12} {:>6}  {:>7.4f}  [{:.4f}, {:.4f}]  {:>5.3f}  {:>7.1f}  {:>7.1f}  {:>5.3f}\n", name,
                     f.trials, f.fitness, f.ci_low, f.ci_high, f.n, f.s, f.d, f.c);
}

void run_evaluate(const EvaluateOptions& o) {
  check_flag("--theta", o.theta, 0.0, 1.0, "θ, the leave probability of a robot alone");
  check_flag_at_least("--rho", o.rho, 0.0, "ρ, the weight of the density estimate");
  const std::vector<fitness::Setting> settings = parse_settings(o.settings);
  const fitness::Protocol protocol = resolve_protocol(o.protocol);
  const fitness::EvaluatorOptions options = evaluator_options(o.protocol);
  fitness::Evaluator evaluator(make_engine(o.protocol.engine), protocol, options);

  const auto started = std::chrono::steady_clock::now();
  const fitness::Evaluation e = evaluator.evaluate_one({o.theta, o.rho, settings}, 0);
  const double wall = std::chrono::duration<double>(std::chrono::steady_clock::now() - started).count();
  const int threads = options.threads > 0 ? options.threads : tbb::this_task_arena::max_concurrency();

  if (o.json) {
    std::cout << evaluate_report(e, protocol, options, wall).dump() << "\n";
  } else {
    std::cout << fmt::format(
        "protocol {}, theta = {}, rho = {}, seed {}, engine {}, {} threads\n"
        "fitness = n · (1 − s/T) · (d/T) · c, quorum {} of {} robots, T = {} s\n\n",
        protocol.name, o.theta, o.rho, options.seed, o.protocol.engine, threads, protocol.choice.quorum,
        protocol.variants.front().scenario.robots, e.overall.T);
    if (!settings.empty()) {
      std::string list;
      for (const fitness::Setting& s : settings)
        list += fmt::format("{}{} = {}", list.empty() ? "" : ", ", s.key, s.value);
      std::cout << "settings for every variant: " << list << "\n\n";
    }
    std::cout << fmt::format("{:<12} {:>6}  {:>7}  {:<16}  {:>5}  {:>7}  {:>7}  {:>5}\n", "variant", "trials",
                             "fitness", "95% CI", "n", "s (s)", "d (s)", "c");
    for (std::size_t v = 0; v < protocol.variants.size(); ++v)
      std::cout << summary_row(protocol.variants[v].name, e.per_variant[v]);
    std::cout << summary_row("overall", e.overall);
    std::cout << fmt::format("\n{} simulations in {:.2f} s wall time\n", e.simulations, wall);
    if (o.protocol.engine == "model")
      std::cout << "engine model is the deterministic ODE: every trial gives the same expected trace, so one trial "
                   "per variant says all (--trials 1) and the CI shows no sampling noise\n";
  }
  // The numbers above are still printed (fitness 0) so that the failure can be seen in context.
  if (!e.valid) throw std::runtime_error("invalid evaluation: " + e.error);
}

}  // namespace

void add_evaluate(CLI::App& app) {
  auto options = std::make_shared<EvaluateOptions>();
  CLI::App* cmd =
      app.add_subcommand("evaluate", "the paper's fitness of one genotype (theta, rho), with n, s, d, c and a 95% CI");
  add_protocol_flags(*cmd, options->protocol);
  cmd->add_option("--theta", options->theta, "theta in [0, 1]: leave probability when alone")->required();
  cmd->add_option("--rho", options->rho, "rho >= 0: weight of the density estimate")->required();
  cmd->add_option("--set", options->settings,
                  "KEY=VALUE[,KEY=VALUE...]: further scenario settings for every variant, the keys an "
                  "N-dimensional space searches (" +
                      ga::extra_setting_keys() + "); repeatable");
  cmd->add_flag("--json", options->json, "one JSON object: fitness, n, s, d, c, ci, simulations, variants, ...");
  cmd->callback([options] { run_evaluate(*options); });
}

}  // namespace swarmtune::cli
