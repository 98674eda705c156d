// swarmtune irace-runner and irace-setup: irace's target-runner protocol on swarmtune, and the
// scenario directory irace runs from (ga/irace.h says what an instance and a cost are).

#include <algorithm>
#include <charconv>
#include <cmath>
#include <cstdint>
#include <filesystem>
#include <iostream>
#include <map>
#include <memory>
#include <optional>
#include <stdexcept>
#include <string>
#include <vector>

#include <fmt/format.h>

#include "experiments/commands/commands.h"
#include "experiments/commands/common.h"
#include "ga/irace.h"
#include "sim/io.h"
#include "sim/scenario.h"

namespace swarmtune::cli {
namespace {

struct RunnerOptions {
  std::string protocol_path;  // empty: the paper's
  std::uint64_t seed = 1;
  std::string engine = "robot";
  std::vector<std::string> positional;  // CONFIG_ID INSTANCE_ID SEED INSTANCE
  std::optional<double> theta, rho, log10_rho;
  // --NAME=VALUE for an N-dimensional space's further parameters (sim::setting_keys() but θ, ρ).
  std::map<std::string, std::optional<double>> settings;
};

// irace's IDs: whole numbers ≥ 1 (irace counts from 1); its seed: a whole number ≥ 0.
std::uint64_t irace_number(const std::string& text, std::string_view field, std::uint64_t lo) {
  std::uint64_t value = 0;
  const char* end = text.data() + text.size();
  const auto [ptr, ec] = std::from_chars(text.data(), end, value);
  if (text.empty() || ec != std::errc{} || ptr != end || value < lo)
    throw std::invalid_argument(
        fmt::format("irace-runner {} = '{}': must be a whole number >= {} "
                    "(irace-runner CONFIG_ID INSTANCE_ID SEED INSTANCE "
                    "--theta=T --log10-rho=G)",
                    field, text, lo));
  return value;
}

void run_runner(const RunnerOptions& o) {
  if (o.positional.size() != 4)
    throw std::invalid_argument(
        fmt::format("irace-runner: {} positional arguments given, expected 4: CONFIG_ID INSTANCE_ID SEED INSTANCE "
                    "(then --theta=T and --log10-rho=G or --rho=R; irace's capping bound is not supported)",
                    o.positional.size()));
  irace_number(o.positional[0], "CONFIG_ID", 1);
  irace_number(o.positional[1], "INSTANCE_ID", 1);
  irace_number(o.positional[2], "SEED", 0);  // checked, not used: the instance fixes the trial
  if (!o.theta) throw std::invalid_argument("irace-runner: --theta is missing (θ in [0, 1])");
  check_flag("--theta", *o.theta, 0.0, 1.0, "θ, the leave probability of a robot alone");
  if (o.rho.has_value() == o.log10_rho.has_value())
    throw std::invalid_argument(
        "irace-runner: give exactly one of --log10-rho=G (the gene, ρ = 10^G) "
        "and --rho=R");
  double rho = 0.0;
  if (o.rho) {
    check_flag_at_least("--rho", *o.rho, 0.0, "ρ, the weight of the density estimate");
    rho = *o.rho;
  } else {
    check_flag("--log10-rho", *o.log10_rho, -300.0, 300.0, "the gene log10 ρ");
    rho = std::pow(10.0, *o.log10_rho);
  }
  const fitness::Protocol protocol =
      o.protocol_path.empty() ? fitness::paper_protocol() : fitness::load_protocol(o.protocol_path);
  fitness::validate(protocol);
  const ga::IraceInstance instance = ga::parse_instance(protocol, o.positional[3]);
  fitness::Candidate candidate{*o.theta, rho};
  for (std::string_view key : sim::setting_keys()) {
    const auto it = o.settings.find(std::string(key));
    if (it == o.settings.end() || !it->second) continue;
    if (!std::isfinite(*it->second))
      throw std::invalid_argument(fmt::format("irace-runner --{} = {}: must be a finite number", key, *it->second));
    candidate.extra.push_back({std::string(key), *it->second});  // the scenario's checks follow
  }
  const ga::IraceCost cost = ga::instance_cost(make_engine(o.engine), protocol, o.seed, candidate, instance);
  if (!cost.valid)
    std::cerr << fmt::format("swarmtune: warning: invalid evaluation ({}); cost 0, fitness 0, the worst\n", cost.error);
  std::cout << fmt::format("{}\n", cost.cost);  // the shortest text that reads back exactly
}

struct SetupOptions {
  ProtocolFlags common;
  ga::IraceSetupOptions setup;
  std::string out;
};

void run_setup(SetupOptions o) {
  const fitness::Protocol protocol = resolve_protocol(o.common);
  o.setup.seed = o.common.seed;
  o.setup.declared = resolve_space(o.common).declared;
  o.setup.engine = o.common.engine;
  make_engine(o.setup.engine);  // an unknown engine is refused now, not by the first runner call
  if (o.setup.binary.empty()) {
    std::error_code ec;
    const auto self = std::filesystem::read_symlink("/proc/self/exe", ec);
    if (ec) throw std::runtime_error("irace-setup: cannot find this binary's path; give --binary");
    o.setup.binary = self.string();
  }
  const std::map<std::string, std::string> files = ga::irace_setup_files(protocol, o.setup);
  sim::require_writable_dir(o.out, "--out");
  for (const auto& [name, content] : files) sim::write_file_atomic(o.out + "/" + name, content);
  std::filesystem::permissions(
      o.out + "/target-runner",
      std::filesystem::perms::owner_exec | std::filesystem::perms::group_exec | std::filesystem::perms::others_exec,
      std::filesystem::perm_options::add);
  std::cout << fmt::format(
      "irace scenario for protocol {} in {}/: {} instances, maxExperiments {}, "
      "runner {}\nrun it: mkdir -p out/irace && Rscript -e 'irace::irace.cmdline()' "
      "--scenario {}/scenario.txt --exec-dir out/irace\n",
      protocol.name, o.out, std::count(files.at("instances.txt").begin(), files.at("instances.txt").end(), '\n'),
      o.setup.max_experiments, o.setup.binary, o.out);
}

}  // namespace

void add_irace(CLI::App& app) {
  auto runner = std::make_shared<RunnerOptions>();
  CLI::App* cmd = app.add_subcommand("irace-runner",
                                     "irace's target runner: CONFIG_ID INSTANCE_ID SEED INSTANCE --theta=T "
                                     "--log10-rho=G prints one cost, −fitness of the instance's one simulation");
  cmd->add_option("arguments", runner->positional, "CONFIG_ID INSTANCE_ID SEED INSTANCE (INSTANCE = VARIANT/TRIAL)");
  cmd->add_option("--protocol", runner->protocol_path, "PROTOCOL.toml (default: the paper's, built in)");
  cmd->add_option("--seed", runner->seed, "master seed of the trials (default 1)")->check(seed_validator());
  cmd->add_option("--engine", runner->engine, "simulation engine (default robot)");
  cmd->add_option("--theta", runner->theta, "theta in [0, 1]");
  cmd->add_option("--log10-rho", runner->log10_rho, "log10 rho (the gene)");
  cmd->add_option("--rho", runner->rho, "rho >= 0 (instead of --log10-rho)");
  for (std::string_view key : sim::setting_keys())
    if (key != "theta" && key != "rho")
      cmd->add_option("--" + std::string(key), runner->settings[std::string(key)],
                      "a further parameter of the space (irace-setup's parameters.txt), in value units");
  cmd->callback([runner] { run_runner(*runner); });

  auto setup = std::make_shared<SetupOptions>();
  CLI::App* s =
      app.add_subcommand("irace-setup",
                         "an irace scenario directory for a protocol: parameters, scenario, instances "
                         "(VARIANT/TRIAL, --trials of them per variant), the protocol and a target-runner script");
  add_protocol_flags(*s, setup->common);
  s->add_option("--out", setup->out, "directory to write")->required();
  s->add_option("--budget", setup->setup.max_experiments,
                "irace's maxExperiments: runner calls = simulations (default 2000)");
  s->add_option("--binary", setup->setup.binary,
                "the swarmtune the target-runner runs; relative = from DIR (default: this binary)");
  s->add_option("--parallel", setup->setup.parallel, "runner processes at once (irace's parallel, default 1)");
  s->callback([setup] { run_setup(*setup); });
}

}  // namespace swarmtune::cli
