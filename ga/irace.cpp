#include "ga/irace.h"

#include <algorithm>
#include <charconv>
#include <cmath>
#include <stdexcept>
#include <vector>

#include <fmt/format.h>

#include "ga/config.h"
#include "fitness/fitness.h"

namespace swarmtune::ga {
namespace {

bool instance_safe(std::string_view name) {
  return !name.empty() && std::all_of(name.begin(), name.end(), [](char ch) {
    return (ch >= 'a' && ch <= 'z') || (ch >= 'A' && ch <= 'Z') || (ch >= '0' && ch <= '9') || ch == '_' || ch == '-' ||
           ch == '.';
  });
}

std::string variant_list(const fitness::Protocol& protocol) {
  std::string out;
  for (const fitness::Variant& v : protocol.variants)
    out += fmt::format("{}{} (trials 0 to {})", out.empty() ? "" : ", ", v.name, v.trials - 1);
  return out;
}

// Single-quoted for sh: every ' becomes '\''.
std::string sh_quote(std::string_view text) {
  std::string out = "'";
  for (char ch : text) out += ch == '\'' ? std::string("'\\''") : std::string(1, ch);
  return out + "'";
}

}  // namespace

std::string instance_name(const fitness::Protocol& protocol, const IraceInstance& instance) {
  return fmt::format("{}/{}", protocol.variants.at(instance.variant).name, instance.trial);
}

IraceInstance parse_instance(const fitness::Protocol& protocol, std::string_view text, std::string_view field) {
  const auto fail = [&](std::string_view why) {
    return std::invalid_argument(
        fmt::format("{} = '{}': {}; an instance is VARIANT/TRIAL with "
                    "protocol {}'s variants {}",
                    field, text, why, protocol.name, variant_list(protocol)));
  };
  const std::size_t slash = text.rfind('/');
  if (slash == std::string_view::npos) throw fail("no '/'");
  const std::string_view name = text.substr(0, slash), number = text.substr(slash + 1);
  const auto it = std::find_if(protocol.variants.begin(), protocol.variants.end(),
                               [&](const fitness::Variant& v) { return v.name == name; });
  if (it == protocol.variants.end()) throw fail(fmt::format("no variant '{}'", name));
  int trial = -1;
  const auto [end, ec] = std::from_chars(number.data(), number.data() + number.size(), trial);
  if (number.empty() || ec != std::errc{} || end != number.data() + number.size())
    throw fail(fmt::format("trial '{}' is not a whole number", number));
  if (trial < 0 || trial >= it->trials) throw fail(fmt::format("trial {} is out of range", trial));
  return {static_cast<std::size_t>(it - protocol.variants.begin()), trial};
}

IraceCost instance_cost(const sim::Engine& engine, const fitness::Protocol& protocol, std::uint64_t seed,
                        const fitness::Candidate& candidate, const IraceInstance& instance) {
  // The evaluator's own layout and seeds: trial first[v] + t of one candidate's batch, round 0.
  const fitness::Candidate candidates[] = {candidate};
  const fitness::BatchPlan plan(protocol, candidates, seed, 0, sim::Stream::trial);
  std::size_t job = 0;
  for (std::size_t v = 0; v < instance.variant; ++v) job += static_cast<std::size_t>(protocol.variants[v].trials);
  job += static_cast<std::size_t>(instance.trial);
  const fitness::JobResult result = plan.run(engine, plan.job(0, job));
  if (!result.error.empty()) return {0.0, false, result.error};
  const fitness::TrialRecord records[] = {result.record};
  return {0.0 - fitness::paper_fitness(records).fitness, true, {}};  // 0 for fitness 0, not -0
}

std::vector<IraceInstance> irace_instances(const fitness::Protocol& protocol) {
  std::vector<IraceInstance> out;
  int most = 0;
  for (const fitness::Variant& v : protocol.variants) most = std::max(most, v.trials);
  for (int t = 0; t < most; ++t)
    for (std::size_t v = 0; v < protocol.variants.size(); ++v)
      if (t < protocol.variants[v].trials) out.push_back({v, t});
  return out;
}

InstanceObjective instance_objective(sim::Engine engine, fitness::Protocol protocol, std::uint64_t seed) {
  const std::vector<IraceInstance> instances = irace_instances(protocol);
  // job_of[k]: instance k's trial within one candidate's batch (first[v] + t, round 0).
  std::vector<std::size_t> job_of;
  for (const IraceInstance& instance : instances) {
    std::size_t job = 0;
    for (std::size_t v = 0; v < instance.variant; ++v) job += static_cast<std::size_t>(protocol.variants[v].trials);
    job_of.push_back(job + static_cast<std::size_t>(instance.trial));
  }
  return [engine = std::move(engine), protocol = std::move(protocol), seed, job_of = std::move(job_of)](
             std::span<const fitness::Candidate> candidates, std::size_t instance) {
    if (instance >= job_of.size())
      throw std::out_of_range(
          fmt::format("irace instance {}: the protocol has {} (0 to {})", instance, job_of.size(), job_of.size() - 1));
    const fitness::BatchPlan plan(protocol, candidates, seed, 0, sim::Stream::trial);
    std::vector<fitness::Evaluation> out(candidates.size());
    for (std::size_t c = 0; c < candidates.size(); ++c) {
      fitness::Evaluation& e = out[c];
      e.candidate = candidates[c];
      e.simulations = 1;
      fitness::JobResult result = plan.run(engine, plan.job(c, job_of[instance]));
      if (!result.error.empty()) {
        e.valid = false;
        e.error = std::move(result.error);
        continue;
      }
      e.trials = {std::move(result.record)};
      e.overall = fitness::paper_fitness(e.trials);
      e.valid = std::isfinite(e.overall.fitness);
    }
    return out;
  };
}

std::map<std::string, std::string> irace_setup_files(const fitness::Protocol& protocol, const IraceSetupOptions& o) {
  if (o.max_experiments < kIraceMinExperiments)
    throw std::invalid_argument(
        fmt::format("--budget = {}: irace needs at least {} experiments "
                    "(one simulation each) for two parameters",
                    o.max_experiments, kIraceMinExperiments));
  if (o.parallel < 1 || o.parallel > 4096)
    throw std::invalid_argument(fmt::format("--parallel = {}: must be in [1, 4096]", o.parallel));
  if (o.binary.empty()) throw std::invalid_argument("--binary: must name the swarmtune binary");
  const fitness::Protocol& p = protocol;
  for (const fitness::Variant& v : p.variants)
    if (!instance_safe(v.name))
      throw std::invalid_argument(
          fmt::format("protocol {}: variant name '{}' cannot be an irace instance name: use letters, digits, "
                      "'_', '-' and '.' only",
                      p.name, v.name));

  std::map<std::string, std::string> files;
  const GeneBounds b = GaConfig{}.bounds;
  files["parameters.txt"] = fmt::format(
      "# swarmtune's genotype box (the GA's): theta in [{}, {}], log10_rho = log10(rho) in [{}, {}]\n"
      "# name      switch           type  range\n"
      "theta       \"--theta=\"       r     ({}, {})\n"
      "log10_rho   \"--log10-rho=\"   r     ({}, {})\n",
      b.theta_min, b.theta_max, b.rho_gene_min, b.rho_gene_max, b.theta_min, b.theta_max, b.rho_gene_min,
      b.rho_gene_max);
  if (!o.declared.empty())
    files["parameters.txt"] += "# the protocol's further [[parameters]], in value units (irace-runner --NAME=VALUE)\n";
  for (const Parameter& q : o.declared) {
    const std::string type =
        fmt::format("{}{}", q.type == ParameterType::integer ? "i" : "r", q.scale == Scale::log10 ? ",log" : "");
    files["parameters.txt"] +=
        fmt::format("{:<11} {:<16} {:<5} ({}, {})\n", q.name, fmt::format("\"--{}=\"", q.name), type, q.lo, q.hi);
  }

  std::string instances;
  for (const IraceInstance& instance : irace_instances(p)) instances += instance_name(p, instance) + "\n";
  files["instances.txt"] = instances;
  const long instance_count = std::count(instances.begin(), instances.end(), '\n');
  files["protocol.toml"] = fitness::protocol_to_toml(p);

  files["target-runner"] = fmt::format(
      "#!/bin/sh\n"
      "# irace's target runner for swarmtune (written by swarmtune irace-setup): irace calls it as\n"
      "#   target-runner CONFIG_ID INSTANCE_ID SEED INSTANCE --theta=T --log10-rho=G\n"
      "# and reads one cost, -fitness of that trial, from its output. $SWARMTUNE overrides the\n"
      "# binary; a relative path is taken from this script's folder.\n"
      "here=$(dirname \"$0\")\n"
      "bin=${{SWARMTUNE:-{}}}\n"
      "case $bin in /*) ;; *) bin=$here/$bin ;; esac\n"
      "exec \"$bin\" irace-runner --protocol \"$here/protocol.toml\" --seed {} --engine {} \"$@\"\n",
      sh_quote(o.binary), o.seed, sh_quote(o.engine));

  files["scenario.txt"] = fmt::format(
      "## irace scenario for swarmtune, protocol {} (written by swarmtune irace-setup).\n"
      "## Run from anywhere: Rscript -e 'irace::irace.cmdline()' --scenario THIS_FILE --exec-dir DIR\n"
      "## (paths below are relative to this file's folder).\n"
      "parameterFile = \"parameters.txt\"\n"
      "trainInstancesFile = \"instances.txt\"\n"
      "trainInstancesDir = \"\"\n"
      "targetRunner = \"target-runner\"\n"
      "## One experiment = one runner call = one simulation.\n"
      "maxExperiments = {}\n"
      "## An instance is one trial with its own seed: the same call gives the same cost.\n"
      "deterministic = 1\n"
      "parallel = {}\n"
      "{}",
      p.name, o.max_experiments, o.parallel,
      // A deterministic race cannot start on more instances than there are (irace's firstTest, 5).
      instance_count < 5 ? fmt::format("firstTest = {}\n", instance_count) : std::string());
  return files;
}

}  // namespace swarmtune::ga
