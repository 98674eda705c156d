#include "experiments/commands/common.h"

#include <algorithm>
#include <atomic>
#include <charconv>
#include <csignal>
#include <cmath>
#include <filesystem>
#include <functional>
#include <stdexcept>
#include <utility>

#include <fmt/format.h>
#include <tbb/task_arena.h>

#include "ga/command_objective.h"
#include "ga/run.h"
#include "ga/space.h"
#include "sim/io.h"
#include "sim/model/engine.h"

namespace swarmtune::cli {

namespace {

constexpr int kMaxTrials = 1'000'000;

// The one global here: MPI makes one job per process, and main() sets this once before any
// command runs, so that every command's evaluators spread their batches over the job.
fitness::Distributor* g_distributor = nullptr;
constexpr int kMaxThreads = 4096;

struct EngineEntry {
  std::string name;
  std::string description;
  std::function<sim::Engine()> make;
};

// The engines a command can run on. Add a line here for a new one (the mean-field model's
// engines land here too); every name is listed in the error for an unknown one.
std::vector<EngineEntry> engine_table() {
  return {
      {"robot", "the fixed-timestep e-puck simulator", [] { return sim::robot_engine(); }},
      {"model", "the mean-field ODE of equation 2 (expected counts; sim/model/engine.h)",
       [] { return sim::model::ode_engine(); }},
      {"ssa", "the exact stochastic (Gillespie) model of equation 2 (sim/model/engine.h)",
       [] { return sim::model::ssa_engine(); }},
  };
}

std::string suffix(std::string_view what) { return what.empty() ? std::string() : fmt::format(" ({})", what); }

}  // namespace

CLI::Validator seed_validator() {
  return CLI::Validator(
      [](std::string& text) -> std::string {
        std::uint64_t value = 0;
        const char* end = text.data() + text.size();
        const bool digits = !text.empty() && text.find_first_not_of("0123456789") == std::string::npos;
        const auto [ptr, ec] = std::from_chars(text.data(), end, value);
        if (digits && ec == std::errc{} && ptr == end) return {};
        return fmt::format("{} is not a whole number in [0, 18446744073709551615]", text);
      },
      "UINT64");
}

void check_flag(std::string_view flag, double value, double lo, double hi, std::string_view what) {
  if (!std::isfinite(value) || value < lo || value > hi)
    throw std::invalid_argument(
        fmt::format("{} = {}: must be a finite number in [{}, {}]{}", flag, value, lo, hi, suffix(what)));
}

void check_flag_at_least(std::string_view flag, double value, double lo, std::string_view what) {
  if (!std::isfinite(value) || value < lo)
    throw std::invalid_argument(fmt::format("{} = {}: must be a finite number >= {}{}", flag, value, lo, suffix(what)));
}

void check_int_flag(std::string_view flag, long long value, long long lo, long long hi, std::string_view what) {
  if (value < lo || value > hi)
    throw std::invalid_argument(fmt::format("{} = {}: must be in [{}, {}]{}", flag, value, lo, hi, suffix(what)));
}

std::unique_ptr<sim::FileLock> claim_out_dir(const std::string& dir, std::initializer_list<const char*> files,
                                             bool replace, std::string_view command) {
  sim::require_writable_dir(dir, "--out");
  auto lock = std::make_unique<sim::FileLock>((std::filesystem::path(dir) / "lock").string(),
                                              fmt::format("another swarmtune {} is writing into {}", command, dir));
  std::string found;
  for (const char* name : files) {
    std::error_code ec;
    if (std::filesystem::exists(std::filesystem::path(dir) / name, ec))
      found += (found.empty() ? "" : ", ") + std::string(name);
  }
  if (!found.empty() && !replace)
    throw std::invalid_argument(
        fmt::format("--out {}: already holds the results of a {} run ({}); pass --replace "
                    "to overwrite them or choose another --out",
                    dir, command, found));
  return lock;
}

std::string first_difference(const nlohmann::json& stored, const nlohmann::json& now, const std::string& prefix) {
  for (const auto& [key, value] : now.items()) {
    const std::string name = prefix + key;
    if (!stored.contains(key)) return fmt::format("{}: absent in the run", name);
    if (value.is_object() && stored[key].is_object()) {
      std::string inner = first_difference(stored[key], value, name + ".");
      if (!inner.empty()) return inner;
    } else if (stored[key] != value) {
      return key == "protocol" ? std::string("the protocol (or --trials)")
                               : fmt::format("{}: {} in the run, {} now", name, stored[key].dump(), value.dump());
    }
  }
  // A key the run recorded and the flags now leave out (objective.direction, written only for
  // --minimize: a resume without it would maximise).
  for (const auto& [key, value] : stored.items())
    if (!now.contains(key))
      return fmt::format("{}{}: {} in the run, absent now{}", prefix, key, value.dump(),
                         key == "direction" ? " (maximize)" : "");
  return {};
}

void check_resume_settings(const std::string& out, const std::string& record, const nlohmann::json& now) {
  const nlohmann::json stored = nlohmann::json::parse(sim::read_file(record, sim::kMaxSettingsBytes), nullptr, false);
  const std::string why = stored.is_object() ? first_difference(stored, now)
                                             : std::filesystem::path(record).filename().string() + " is damaged";
  if (!why.empty())
    throw std::invalid_argument(
        fmt::format("--resume: {} was run with other settings ({}); resume with the same flags", out, why));
}

std::vector<std::string> split_list_flag(std::string_view flag, const std::string& text) {
  std::vector<std::string> items;
  std::size_t start = 0;
  for (int place = 1;; ++place) {
    const std::size_t end = text.find(',', start);
    std::string item = text.substr(start, end == std::string::npos ? std::string::npos : end - start);
    if (item.empty())
      throw std::invalid_argument(
          fmt::format("{} = '{}': item {} is empty; give a comma-separated list of names "
                      "with no empty item",
                      flag, text, place));
    if (std::find(items.begin(), items.end(), item) != items.end())
      throw std::invalid_argument(
          fmt::format("{} = '{}': {} is given twice (item {}); each may appear once", flag, text, item, place));
    items.push_back(std::move(item));
    if (end == std::string::npos) break;
    start = end + 1;
  }
  return items;
}

void add_protocol_flags(CLI::App& command, ProtocolFlags& flags) {
  command.add_option("protocol", flags.protocol_path, "PROTOCOL.toml (default: the paper's protocol, built in)");
  command.add_option("--trials", flags.trials,
                     "trials per protocol variant (default: the protocol's; 50 + 50 for the paper)");
  command.add_option("--seed", flags.seed, "master seed (default 1)")->check(seed_validator());
  command.add_option("--threads", flags.threads, "worker threads (default 0 = all)");
  std::string engines;
  for (const std::string& name : engine_names()) engines += (engines.empty() ? "" : ", ") + name;
  command.add_option("--engine", flags.engine, fmt::format("simulation engine: {} (default robot)", engines));
}

void validate(const ProtocolFlags& flags) {
  if (flags.trials) check_int_flag("--trials", *flags.trials, 1, kMaxTrials, "trials per variant");
  check_int_flag("--threads", flags.threads, 0, kMaxThreads, "0 = all hardware threads");
}

fitness::Protocol resolve_protocol(const ProtocolFlags& flags) {
  validate(flags);
  fitness::Protocol protocol =
      flags.protocol_path.empty() ? fitness::paper_protocol() : fitness::load_protocol(flags.protocol_path);
  if (flags.trials) fitness::override_trials(protocol, *flags.trials);
  fitness::validate(protocol);
  // A [[parameters]] table is checked by every command that takes the file, also those that do
  // not search it (evaluate): a bad table is never silently ignored.
  if (!flags.protocol_path.empty()) (void)resolve_space(flags);
  return protocol;
}

ga::GaConfig resolve_space(const ProtocolFlags& flags) {
  if (flags.protocol_path.empty()) return {};
  return ga::parse_ga_config(sim::read_file(flags.protocol_path, sim::kMaxSettingsBytes), flags.protocol_path);
}

fitness::EvaluatorOptions evaluator_options(const ProtocolFlags& flags) {
  validate(flags);
  fitness::EvaluatorOptions options;
  options.seed = flags.seed;
  options.threads = flags.threads;
  options.engine = flags.engine;
  options.distributor = g_distributor;
  return options;
}

void use_distributor(fitness::Distributor* distributor) { g_distributor = distributor; }

fitness::Distributor* distributor() { return g_distributor; }

std::unique_ptr<fitness::Jobs> program_jobs(const std::string& objective_toml,
                                            std::span<const fitness::Candidate> candidates, std::uint64_t seed,
                                            std::uint64_t round, sim::Stream purpose) {
  const ga::ProgramObjective p = ga::parse_program_toml(objective_toml, "the objective rank 0 sent");
  return ga::command_jobs({p.command, p.trials, p.timeout, 0, seed, purpose}, candidates, round);
}

std::vector<std::string> engine_names() {
  std::vector<std::string> names;
  for (const EngineEntry& entry : engine_table()) names.push_back(entry.name);
  return names;
}

sim::Engine make_engine(const std::string& name) {
  std::string valid;
  for (const EngineEntry& entry : engine_table()) {
    if (entry.name == name) return entry.make();
    valid += fmt::format("{}{} ({})", valid.empty() ? "" : ", ", entry.name, entry.description);
  }
  throw std::invalid_argument(fmt::format("--engine = {}: unknown engine; valid engines: {}", name, valid));
}

nlohmann::json to_json(const fitness::FitnessSummary& f) {
  return {{"fitness", f.fitness},
          {"n", f.n},
          {"s", f.s},
          {"d", f.d},
          {"c", f.c},
          {"T", f.T},
          {"trials", f.trials},
          {"choices", f.choices},
          {"ci", {f.ci_low, f.ci_high}}};
}

nlohmann::json to_json(const fitness::Evaluation& e, const fitness::Protocol& protocol) {
  nlohmann::json out = {{"theta", e.candidate.theta}, {"rho", e.candidate.rho}};
  for (const fitness::Setting& setting : e.candidate.extra) out[setting.key] = setting.value;  // N-dim spaces
  out.update(to_json(e.overall));
  out["simulations"] = e.simulations;
  out["valid"] = e.valid;
  if (!e.valid) out["error"] = e.error;
  nlohmann::json variants = nlohmann::json::array();
  for (std::size_t v = 0; v < e.per_variant.size(); ++v) {
    nlohmann::json item = {{"name", v < protocol.variants.size() ? protocol.variants[v].name : ""}};
    item.update(to_json(e.per_variant[v]));
    variants.push_back(std::move(item));
  }
  out["variants"] = std::move(variants);
  return out;
}

nlohmann::json evaluate_report(const fitness::Evaluation& e, const fitness::Protocol& protocol,
                               const fitness::EvaluatorOptions& options, double wall_s) {
  nlohmann::json out = to_json(e, protocol);
  out["protocol"] = protocol.name;
  out["seed"] = options.seed;
  out["engine"] = options.engine;
  out["threads"] = options.threads > 0 ? options.threads : tbb::this_task_arena::max_concurrency();
  out["wall_s"] = wall_s;
  return out;
}

// --set KEY=VALUE (repeatable, or comma-separated): the settings an N-dimensional space searches
// (ga/space.h), as the Python module's params take them. Values are checked by the scenario's
// validate() when the evaluator applies them.
std::vector<fitness::Setting> parse_settings(const std::vector<std::string>& items) {
  std::vector<fitness::Setting> out;
  for (const std::string& group : items)
    for (const ga::Assignment& a : ga::split_assignments(group)) {
      if (!a.has_value || a.name.empty())
        throw std::invalid_argument(
            fmt::format("--set {}: must be KEY=VALUE (keys: {})", a.item, ga::extra_setting_keys()));
      if (a.name == "theta" || a.name == "rho")
        throw std::invalid_argument(fmt::format("--set {}: give {} with --{}", a.item, a.name, a.name));
      if (!sim::is_setting_key(a.name))
        throw std::invalid_argument(fmt::format("--set {}: '{}' is not a scenario setting (keys: {})", a.item, a.name,
                                                ga::extra_setting_keys()));
      if (!a.value)
        throw std::invalid_argument(
            fmt::format("--set {}: '{}' is not a finite number", a.item, a.item.substr(a.name.size() + 1)));
      for (const fitness::Setting& s : out)
        if (s.key == a.name) throw std::invalid_argument(fmt::format("--set {}: {} is given twice", a.item, a.name));
      out.push_back({a.name, *a.value});
    }
  return out;
}

namespace {
// The one global: a signal handler can only reach a flag (and make async-signal-safe calls:
// kill, sigaction, raise). A lock-free atomic is safe in a handler and may be read from the
// evaluator's worker threads (the held-out stage's stop check) without a data race.
std::atomic<int> g_interrupted{0};
static_assert(std::atomic<int>::is_always_lock_free);
// SIGTERM also stops a program objective's runs at once (their groups killed, the objective
// throws fitness::Stopped), as it stops the simulator's batches between trials; Ctrl-C lets them
// finish with the generation. The same signal a second time ends the process at once by its
// default action, after killing the program runs' groups, so that none outlives swarmtune.
extern "C" void on_interrupt(int signal) {
  const int earlier = g_interrupted.exchange(signal, std::memory_order_relaxed);
  if (signal == SIGTERM || earlier == signal) ga::stop_program_runs();
  if (earlier != signal) return;
  struct sigaction default_action {};
  default_action.sa_handler = SIG_DFL;
  sigemptyset(&default_action.sa_mask);
  sigaction(signal, &default_action, nullptr);
  raise(signal);  // delivered when this handler returns (the signal is blocked while it runs)
}
}  // namespace

void install_interrupt_handler() {
  struct sigaction action {};
  action.sa_handler = on_interrupt;
  sigemptyset(&action.sa_mask);
  sigaction(SIGINT, &action, nullptr);
  sigaction(SIGTERM, &action, nullptr);
}

int interrupted_signal() { return g_interrupted.load(std::memory_order_relaxed); }

}  // namespace swarmtune::cli
