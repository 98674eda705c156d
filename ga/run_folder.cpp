#include "ga/run_folder.h"

#include <algorithm>
#include <charconv>
#include <cerrno>
#include <chrono>
#include <cstdlib>
#include <cstring>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <span>
#include <limits>
#include <optional>
#include <sstream>
#include <stdexcept>
#include <string_view>

#include <fcntl.h>
#include <sys/file.h>
#include <unistd.h>

#include <fmt/format.h>
#include <nlohmann/json.hpp>
#include <toml++/toml.h>

#include "fitness/protocol_toml.h"
#include "ga/breed.h"
#include "ga/config_toml.h"
#include "sim/checksum.h"
#include "sim/io.h"

namespace swarmtune::ga {
namespace {

namespace fs = std::filesystem;
using Json = nlohmann::ordered_json;

// /2 adds "checksum" (over the rest of the object, as written) and is validated field by field;
// /1 files (no checksum) are still read, with the same field checks.
constexpr const char* kFormat = "swarmtune-evolve-checkpoint/2";
constexpr const char* kFormatV1 = "swarmtune-evolve-checkpoint/1";
// The paper's columns; a declared setting adds best_NAME after best_rho (csv_header), so a (θ, ρ)
// run's file is what it always was. A program's run has best_NAME for each of its parameters and
// no n, s, d, c (a program has no notion of them).
constexpr const char* kCsvHeader =
    "generation,best_theta,best_rho,best_fitness,mean_fitness,std_fitness,best_n,best_s,best_d,"
    "best_c,distinct,invalid,simulations,wall_seconds\n";
constexpr const char* kProgramCsvTail =
    ",best_fitness,mean_fitness,std_fitness,distinct,invalid,simulations,wall_seconds\n";

std::string csv_header(const GaConfig& config) {
  std::string names;
  for (const Parameter& p : config.declared) names += ",best_" + p.name;
  if (!is_paper_space(config)) return "generation" + names + kProgramCsvTail;
  std::string header = kCsvHeader;
  header.insert(header.find(",best_fitness"), names);
  return header;
}

std::string path_in(const std::string& dir, const char* name) { return (fs::path(dir) / name).string(); }

// [gene, gene, ...], the space's order (the paper: [θ, ρ gene, declared genes...]).
Json genotype_json(const Genotype& g) {
  Json j = Json::array();
  for (double gene : g.genes) j.push_back(gene);
  return j;
}

// The checkpoint's own fields, checked one by one before anything is trusted: a damaged file is
// refused naming the file, the field, the value and what is allowed.
class CheckpointReader {
 public:
  CheckpointReader(const Json& j, std::string path) : j_(j), path_(std::move(path)) {}

  [[noreturn]] void fail(std::string_view field, const Json* value, std::string_view allowed) const {
    std::string shown = value ? value->dump() : std::string("(missing)");
    if (shown.size() > 80) shown = shown.substr(0, 77) + "...";
    throw std::runtime_error(fmt::format("checkpoint {} is damaged: {} = {}: {}", path_, field, shown, allowed));
  }
  const Json& at(std::string_view key) const {
    const auto it = j_.find(key);
    if (it == j_.end()) fail(key, nullptr, "missing");
    return *it;
  }
  std::uint64_t count(std::string_view key, std::uint64_t most) const {
    const Json& v = at(key);
    if (!v.is_number_unsigned() || v.get<std::uint64_t>() > most)
      fail(key, &v, fmt::format("must be a whole number in [0, {}]", most));
    return v.get<std::uint64_t>();
  }
  double real(std::string_view key) const {
    const Json& v = at(key);
    if (!v.is_number() || !std::isfinite(v.get<double>()) || v.get<double>() < 0.0)
      fail(key, &v, "must be a finite number >= 0");
    return v.get<double>();
  }
  // An optional "fnv1a64:" + 16 hex digits field: nullopt when absent (an older checkpoint).
  std::optional<std::uint64_t> file_hash(std::string_view key) const {
    const auto it = j_.find(key);
    if (it == j_.end()) return std::nullopt;
    const std::string text = it->is_string() ? it->get<std::string>() : std::string();
    std::uint64_t h = 0;
    const char* digits = text.data() + 8;
    const auto [end, error] = std::from_chars(digits, text.data() + text.size(), h, 16);
    if (!text.starts_with("fnv1a64:") || text.size() != 24 || error != std::errc() || end != text.data() + 24)
      fail(key, &*it, "must be \"fnv1a64:\" and 16 hex digits");
    return h;
  }
  std::string text(std::string_view key) const {
    const Json& v = at(key);
    if (!v.is_string() || v.get_ref<const std::string&>().empty()) fail(key, &v, "must be a non-empty string");
    return v.get<std::string>();
  }
  Genotype genotype(const std::string& field, const Json& v, const GaConfig& config) const {
    const std::size_t n = dimension(config);
    bool numbers = v.is_array() && v.size() == n;
    for (std::size_t i = 0; numbers && i < n; ++i) numbers = v[i].is_number();
    std::string names;
    for (const std::string& name : parameter_names(config)) names += (names.empty() ? "" : ", ") + name;
    if (is_paper_space(config) && n == 2) names = "theta, rho_gene";
    if (!numbers) fail(field, &v, fmt::format("must be [{}], {} numbers (one gene per parameter)", names, n));
    std::vector<double> gene_values;
    for (std::size_t i = 0; i < n; ++i) gene_values.push_back(v[i].get<double>());
    const Genotype g = from_genes(gene_values);
    if (!within(g, config)) {
      std::string bounds;
      const std::vector<Parameter> space = parameters(config);
      for (std::size_t i = 0; i < space.size(); ++i)
        bounds += fmt::format("{}{} in [{}, {}]", i == 0 ? "" : ", ",
                              is_paper_space(config) && i == 1 ? std::string("rho_gene") : space[i].name,
                              space[i].gene_lo(), space[i].gene_hi());
      fail(field, &v, fmt::format("genes must lie in the run's bounds: {}", bounds));
    }
    return g;
  }

 private:
  const Json& j_;
  std::string path_;
};

Json checkpoint_json(const Checkpoint& c) {
  Json j;
  j["format"] = kFormat;
  j["seed"] = c.seed;
  j["next_generation"] = c.state.generation;
  j["simulations"] = c.simulations;
  j["wall_seconds"] = c.wall_seconds;
  j["generations_csv_bytes"] = c.csv_bytes;
  j["evaluations_jsonl_bytes"] = c.jsonl_bytes;
  if (c.csv_hash) j["generations_csv_checksum"] = fmt::format("fnv1a64:{:016x}", *c.csv_hash);
  if (c.jsonl_hash) j["evaluations_jsonl_checksum"] = fmt::format("fnv1a64:{:016x}", *c.jsonl_hash);
  Json population = Json::array();
  for (const Genotype& g : c.state.population) population.push_back(genotype_json(g));
  j["population"] = std::move(population);  // [θ, ρ gene] per genotype, exact doubles
  Json top = Json::array();
  for (const Ranked& r : c.last_top)
    top.push_back(Json{{"genotype", genotype_json(r.genotype)}, {"fitness", r.fitness}});
  j["last_top"] = std::move(top);
  j["ga_toml"] = c.ga_toml;
  j["protocol_toml"] = c.protocol_toml;
  j["engine"] = c.engine;
  return j;
}

void write_checkpoint(const std::string& dir, const Checkpoint& c) {
  Json j = checkpoint_json(c);
  // The checksum covers the object as dumped without it; the reader re-dumps what it parsed
  // (nlohmann's dump is canonical for what it parses: ordered keys, shortest round-trip numbers).
  j["checksum"] = sim::checksum(j.dump(1));
  sim::write_file_atomic(path_in(dir, "checkpoint.json"), j.dump(1) + "\n");
}

Checkpoint parse_checkpoint(std::string_view text, const std::string& path) {
  Json j;
  try {
    j = Json::parse(text);
  } catch (const nlohmann::json::exception& e) {
    throw std::runtime_error(fmt::format("checkpoint {} is damaged: not JSON ({})", path, e.what()));
  }
  if (!j.is_object()) throw std::runtime_error(fmt::format("checkpoint {} is damaged: not a JSON object", path));
  const CheckpointReader r(j, path);
  const Json& format = r.at("format");
  const bool v1 = format == kFormatV1;
  if (!v1 && format != kFormat)
    r.fail("format", &format, fmt::format("must be \"{}\" (or the older \"{}\")", kFormat, kFormatV1));
  if (!v1) {
    Json body = j;
    const Json stored = r.at("checksum");
    body.erase("checksum");
    const std::string expected = sim::checksum(body.dump(1));
    if (stored != expected)
      r.fail("checksum", &stored,
             fmt::format("does not match the file's content ({}): the file was cut or edited", expected));
  }
  Checkpoint c;
  c.ga_toml = r.text("ga_toml");
  c.engine = r.text("engine");
  GaConfig config;
  try {
    // A program's space names its parameters freely; the simulator's are its settings.
    config = parse_ga_config(c.ga_toml, path + " ga_toml", c.engine == kProgramEngine);
    validate(config);
  } catch (const std::exception& e) {
    r.fail("ga_toml", &r.at("ga_toml"), fmt::format("is not a valid [ga] configuration: {}", sim::one_line(e.what())));
  }
  // The writer stores to_toml(config) itself, so anything else (an empty or partial table that
  // would silently fall back to defaults) is damage.
  if (to_toml(config) != c.ga_toml)
    r.fail("ga_toml", &r.at("ga_toml"), "is not the resolved [ga] table a run writes (every key, in order)");
  c.protocol_toml = r.text("protocol_toml");
  c.seed = r.count("seed", std::numeric_limits<std::uint64_t>::max());
  c.state.generation = r.count("next_generation", static_cast<std::uint64_t>(config.generations));
  c.simulations = static_cast<long>(r.count("simulations", std::numeric_limits<long>::max()));
  c.wall_seconds = r.real("wall_seconds");
  c.csv_bytes = r.count("generations_csv_bytes", std::numeric_limits<std::int64_t>::max());
  c.jsonl_bytes = r.count("evaluations_jsonl_bytes", std::numeric_limits<std::int64_t>::max());
  c.csv_hash = r.file_hash("generations_csv_checksum");
  c.jsonl_hash = r.file_hash("evaluations_jsonl_checksum");

  const Json& population = r.at("population");
  if (!population.is_array() || population.size() != static_cast<std::size_t>(config.population))
    r.fail("population", &population,
           fmt::format("must be an array of population = {} genotypes (ga_toml)", config.population));
  for (std::size_t i = 0; i < population.size(); ++i)
    c.state.population.push_back(r.genotype(fmt::format("population[{}]", i), population[i], config));

  const Json& top = r.at("last_top");
  // Generation 0 has no previous generation; every later one ranked at least one genotype.
  const std::size_t least = c.state.generation > 0 ? 1 : 0;
  const std::size_t most = c.state.generation > 0 ? static_cast<std::size_t>(config.population) : 0;
  if (!top.is_array() || top.size() < least || top.size() > most)
    r.fail("last_top", &top,
           fmt::format("must be an array of {} to {} ranked genotypes at next_generation = {}", least, most,
                       c.state.generation));
  for (std::size_t i = 0; i < top.size(); ++i) {
    const std::string field = fmt::format("last_top[{}]", i);
    if (!top[i].is_object() || !top[i].contains("genotype") || !top[i].contains("fitness"))
      r.fail(field, &top[i], "must be {\"genotype\": [theta, rho_gene], \"fitness\": number or null}");
    const Json& f = top[i]["fitness"];
    if (!f.is_null() && !(f.is_number() && std::isfinite(f.get<double>())))
      r.fail(field + ".fitness", &f, "must be a finite number or null (an invalid evaluation)");
    c.last_top.push_back(
        {r.genotype(field + ".genotype", top[i]["genotype"], config), f.is_null() ? std::nan("") : f.get<double>()});
  }
  return c;
}

Checkpoint read_checkpoint(const std::string& dir) {
  const std::string path = path_in(dir, "checkpoint.json");
  return parse_checkpoint(sim::read_file(path), path);
}

// Appends and reports the file's new length.
std::uintmax_t append(const std::string& path, const std::string& text) {
  {
    std::ofstream out(path, std::ios::binary | std::ios::app);
    out << text;
    out.flush();
    if (!out) throw std::runtime_error("cannot append to " + path);
  }
  return fs::file_size(path);
}

// Before a resume cuts generations.csv and evaluations.jsonl back to the checkpoint's lengths,
// what it keeps must be exactly the checkpoint's generations and what it drops only what a killed
// generation (or the held-out phase of a finished run) appended after it; anything else means the
// checkpoint and the files disagree, and cutting would destroy results.
std::size_t count_lines(std::string_view text) { return static_cast<std::size_t>(std::ranges::count(text, '\n')); }

void verify_cut(const std::string& path, std::string_view text, std::uintmax_t keep, std::size_t expected_lines,
                const char* unit, const std::function<bool(std::string_view)>& droppable) {
  const auto fail = [&](const std::string& why) {
    throw std::runtime_error(
        fmt::format("{}: {}; the checkpoint and the file disagree, refusing to cut it (move "
                    "the run aside or resume from a copy)",
                    path, why));
  };
  if (text.size() < keep)
    fail(fmt::format("has {} bytes but the checkpoint recorded {}: the file was cut or replaced", text.size(), keep));
  const std::string_view kept = text.substr(0, keep);
  if (!kept.empty() && kept.back() != '\n') fail(fmt::format("the checkpoint's length {} ends inside a line", keep));
  if (count_lines(kept) != expected_lines)
    fail(fmt::format("its first {} bytes hold {} lines, the checkpoint's generations need {} ({})", keep,
                     count_lines(kept), expected_lines, unit));
  std::string_view rest = text.substr(keep);
  while (!rest.empty()) {
    const std::size_t end = rest.find('\n');
    if (end == std::string_view::npos) break;  // a torn last line: the write a kill interrupted
    const std::string_view line = rest.substr(0, end);
    if (!droppable(line))
      fail(fmt::format("beyond the checkpoint's {} bytes it holds \"{}\", which no interrupted generation wrote", keep,
                       line.substr(0, 80)));
    rest.remove_prefix(end + 1);
  }
}

void truncate_to(const std::string& path, std::uintmax_t bytes) {
  const std::uintmax_t have = fs::exists(path) ? fs::file_size(path) : 0;
  if (have < bytes)
    throw std::runtime_error(
        fmt::format("{} has {} bytes but the checkpoint recorded {}: the file was cut or replaced; "
                    "the run cannot be resumed exactly",
                    path, have, bytes));
  if (have > bytes) fs::resize_file(path, bytes);
}

std::string real(double value) { return fmt::format("{}", value); }

// A point's keys: the paper's theta, rho, rho_gene and each declared setting's value; a
// program's parameters by name (a categorical's choice as text).
void put_point(Json& j, const GaConfig& config, const Genotype& genotype, const fitness::Candidate& candidate) {
  if (is_paper_space(config)) {
    j["theta"] = candidate.theta;
    j["rho"] = candidate.rho;
    j["rho_gene"] = genotype.genes.at(1);
  }
  for (const fitness::Setting& setting : candidate.extra) {
    if (setting.text.empty()) j[setting.key] = setting.value;
    else j[setting.key] = setting.text;
  }
}

Json evaluation_line(const GaConfig& config, const char* phase, std::uint64_t generation, std::size_t index,
                     const Genotype& genotype, const fitness::Evaluation& e) {
  Json j;
  j["phase"] = phase;
  j["generation"] = generation;
  j["index"] = index;
  put_point(j, config, genotype, e.candidate);
  j["fitness"] = oriented(score(e), config.direction);  // the user's value, as the program printed it
  if (is_paper_space(config)) {
    j["n"] = e.overall.n;
    j["s"] = e.overall.s;
    j["d"] = e.overall.d;
    j["c"] = e.overall.c;
  }
  j["simulations"] = e.simulations;
  j["valid"] = e.valid;
  if (!e.error.empty()) j["error"] = e.error;
  return j;
}

std::string generation_lines(const GaConfig& config, const GaState& state, const GenerationStats& stats,
                             std::span<const fitness::Evaluation> evaluations) {
  std::vector<int> rank(evaluations.size());
  for (std::size_t r = 0; r < stats.ranked.size(); ++r) rank[stats.ranked[r]] = static_cast<int>(r);
  const auto elite = static_cast<std::size_t>(elite_count(config));
  std::string out;
  for (std::size_t i = 0; i < evaluations.size(); ++i) {
    Json j = evaluation_line(config, "train", state.generation, i, state.population[i], evaluations[i]);
    j["rank"] = rank[i];
    j["clone"] = state.generation > 0 && i < elite;  // positions [0, elite) are clones
    out += j.dump() + "\n";
  }
  return out;
}

std::string csv_row(const GaConfig& config, const GenerationStats& stats, const fitness::Evaluation& best,
                    long simulations, double wall_seconds) {
  // The user's values: a minimised objective's best is its lowest (the std is the same either way).
  const double best_fitness = oriented(stats.best_fitness, config.direction);
  const double mean_fitness = oriented(stats.mean_fitness, config.direction);
  std::string extra;  // best_NAME columns of the declared parameters
  for (const fitness::Setting& setting : best.candidate.extra) {
    extra += ',';  // appended in two steps: GCC 12 warns falsely (-Wrestrict) on "," + string here
    extra += setting.text.empty() ? real(setting.value) : setting.text;
  }
  if (!is_paper_space(config))
    return fmt::format("{}{},{},{},{},{},{},{},{:.3f}\n", stats.generation, extra, real(best_fitness),
                       real(mean_fitness), real(stats.std_fitness), stats.distinct, stats.invalid, simulations,
                       wall_seconds);
  return fmt::format("{},{},{}{},{},{},{},{},{},{},{},{},{},{},{:.3f}\n", stats.generation, real(best.candidate.theta),
                     real(best.candidate.rho), extra, real(best_fitness), real(mean_fitness), real(stats.std_fitness),
                     real(best.overall.n), real(best.overall.s), real(best.overall.d), real(best.overall.c),
                     stats.distinct, stats.invalid, simulations, wall_seconds);
}

// `simulated`: the simulator's outcome counts (n, s, d, c), which a program has no notion of.
Json hall_json(const GaConfig& config, const HallOfFameEntry& h, bool simulated) {
  Json j;
  put_point(j, config, h.genotype, h.candidate);
  const fitness::Evaluation held_out = oriented(h.held_out, config.direction);  // the user's values
  j["fitness"] = score(held_out);
  j["ci"] = Json::array({held_out.overall.ci_low, held_out.overall.ci_high});
  if (simulated) {
    j["n"] = h.held_out.overall.n;
    j["s"] = h.held_out.overall.s;
    j["d"] = h.held_out.overall.d;
    j["c"] = h.held_out.overall.c;
  }
  j["trials"] = h.held_out.overall.trials;
  j["training_fitness"] = oriented(h.training_fitness, config.direction);
  return j;
}

[[noreturn]] void reject_run_field(const std::string& source, const std::string& field, const toml::node& value,
                                   std::string_view allowed) {
  std::ostringstream shown;
  if (value.is_table()) shown << "(a table)";
  else if (value.is_array()) shown << "(an array)";
  else value.visit([&shown](const auto& v) { shown << v; });
  throw std::invalid_argument(fmt::format("{}: {} = {}: {}", source, field, shown.str(), allowed));
}

// The [objective] table of a program's run (program_toml's inverse), every field checked.
ProgramObjective program_from(const toml::table& root, const std::string& source);

// The stored protocol text against the resolved one, by value: a checkpoint written by another
// version of protocol_to_toml (other number formatting, another key order) still matches.
std::string engine_phrase(const std::string& engine) {
  return engine == kProgramEngine ? std::string("--objective-command (a program)") : "--engine " + engine;
}

bool same_protocol(const std::string& stored, const std::string& resolved) {
  if (stored == resolved) return true;
  try {
    return fitness::protocol_to_toml(fitness::parse_protocol(stored, "the checkpoint's protocol")) == resolved;
  } catch (const std::invalid_argument&) {
    return false;
  }
}

void check_same_run(const RunSpec& spec, const Checkpoint& c, const std::string& dir) {
  if (c.seed != spec.seed)
    throw std::runtime_error(
        fmt::format("{} was run with --seed {}, not {}; resume with the same seed", dir, c.seed, spec.seed));
  if (c.engine != spec.engine)
    throw std::runtime_error(c.engine == kProgramEngine || spec.engine == kProgramEngine
                                 ? fmt::format("{} was run with {}, not {}; resume it as it was run", dir,
                                               engine_phrase(c.engine), engine_phrase(spec.engine))
                                 : fmt::format("{} was run with --engine {}, not {}; resume with the same engine", dir,
                                               c.engine, spec.engine));
  GaConfig stored = parse_ga_config(c.ga_toml, dir + "/checkpoint.json", c.engine == kProgramEngine);
  // Its scores, best-so-far and checkpointed finalists are all in one sense: one line, not the
  // whole [ga] table below.
  if (stored.direction != spec.ga.direction)
    throw std::runtime_error(
        fmt::format("{} was run to {} the objective, not to {}; resume it in its direction ({}, or neither flag)", dir,
                    to_string(stored.direction), to_string(spec.ga.direction),
                    stored.direction == Direction::minimize ? "--minimize" : "--maximize"));
  // What a resume may change: how long the run goes on, and how its answer is chosen at the
  // end (nothing of these reaches the training generations).
  stored.generations = spec.ga.generations;
  stored.held_out_trials = spec.ga.held_out_trials;
  stored.reevaluate_top = spec.ga.reevaluate_top;
  stored.hall_of_fame = spec.ga.hall_of_fame;
  if (stored.initial != spec.ga.initial)
    throw std::runtime_error(
        fmt::format("{} was started from {} point(s) of its own (--from, [[ga.initial]]), not these {}; resume "
                    "without --from (the checkpoint holds them)",
                    dir, stored.initial.size(), spec.ga.initial.size()));
  if (to_toml(stored) != to_toml(spec.ga))
    throw std::runtime_error(
        fmt::format("{} was run with a different GA configuration (population or another [ga] setting); "
                    "resume with the stored one:\n{}",
                    dir, c.ga_toml));
  if (c.engine == kProgramEngine) {
    const ProgramObjective was = parse_program_toml(c.protocol_toml, dir + "/checkpoint.json protocol_toml");
    const ProgramObjective now = parse_program_toml(spec.protocol_toml, "the resumed run's objective");
    // One line naming the first setting that differs, with both values.
    std::string differs;
    if (was.command != now.command)
      differs =
          fmt::format("command '{}' in the run, '{}' now", sim::one_line(was.command), sim::one_line(now.command));
    else if (was.trials != now.trials)
      differs = fmt::format("trials {} in the run, {} now (--objective-trials)", was.trials, now.trials);
    else if (was.timeout != now.timeout)
      differs = fmt::format("timeout {} s in the run, {} s now (--objective-timeout)", was.timeout, now.timeout);
    if (!differs.empty())
      throw std::runtime_error(fmt::format(
          "{} was run with another objective ({}); resume with the stored one, or leave the --objective-* flags out",
          dir, differs));
  } else if (!same_protocol(c.protocol_toml, spec.protocol_toml)) {
    throw std::runtime_error(
        fmt::format("{} was run with a different protocol or --trials; resume with the same ones", dir));
  }
  if (spec.ga.generations < 0 || c.state.generation > static_cast<std::uint64_t>(spec.ga.generations))
    throw std::runtime_error(
        fmt::format("{} already holds {} generations; --generations must be at "
                    "least that",
                    dir, c.state.generation));
}

// What a resume keeps of a file must hash to what the checkpoint recorded; a checkpoint without a
// record (written before there was one) gets it from what is kept, as its resume always trusted.
void check_kept_hash(const std::string& path, std::string_view kept, std::optional<std::uint64_t>& recorded) {
  const std::uint64_t h = sim::fnv1a64(kept);
  if (recorded && *recorded != h)
    throw std::runtime_error(
        fmt::format("{}: its first {} bytes (the checkpoint's generations) do not match the checkpoint's checksum "
                    "(fnv1a64:{:016x}, the file has fnv1a64:{:016x}): a row was edited or damaged; refusing to "
                    "resume from it (move the run aside or resume from a copy)",
                    path, kept.size(), *recorded, h));
  recorded = h;
}

}  // namespace

// ---- RunFolder ----

RunFolder::RunFolder(const RunSpec& spec)
    : spec_(spec),
      dir_(spec.out_dir),
      csv_path_(path_in(dir_, "generations.csv")),
      jsonl_path_(path_in(dir_, "evaluations.jsonl")),
      gz_path_(jsonl_path_ + ".gz") {
  keep_gz_ = spec.gzip_evaluations || fs::exists(gz_path_);
  if (spec.resume && !has_checkpoint(dir_))
    throw std::runtime_error("no checkpoint.json in " + dir_ + " to resume; run without --resume");
  fs::create_directories(dir_);
  // Held for the run's lifetime, so two processes never append to one run directory; the kernel
  // drops it when the process dies, kill -9 included.
  lock_ = std::make_unique<sim::FileLock>(path_in(dir_, "lock"), "another swarmtune evolve is running in " + dir_);
  if (spec.resume) resume();
  else start_afresh();
  if (!complete_) sim::write_file_atomic(path_in(dir_, "config.toml"), config_toml(spec));
}

RunFolder::~RunFolder() = default;

// The copy is written before the checkpoint that counts what it holds, so it is never behind a
// checkpoint; a kill between the two leaves it one interrupted generation ahead, which a resume
// drops like any torn generation.
void RunFolder::refresh_gz() {
  if (keep_gz_) sim::write_file_atomic(gz_path_, sim::gzip(sim::read_file(jsonl_path_)));
}

void RunFolder::resume() {
  const GaConfig& config = spec_.ga;
  c_ = read_checkpoint(dir_);
  check_same_run(spec_, c_, dir_);
  const std::uint64_t done = c_.state.generation;
  const std::string csv = fs::exists(csv_path_) ? sim::read_file(csv_path_) : std::string();
  if (!csv.starts_with(csv_header(config)))
    throw std::runtime_error(fmt::format("{}: does not start with the generations header; cannot resume", csv_path_));
  verify_cut(csv_path_, csv, c_.csv_bytes, done + 1, "a header and one row per generation",
             [done](std::string_view line) { return line.starts_with(fmt::format("{},", done)); });
  check_kept_hash(csv_path_, std::string_view(csv).substr(0, c_.csv_bytes), c_.csv_hash);
  // A committed run keeps only the gzip copy (the plain file is ignored by git): restore the
  // plain file from it when it is missing or shorter than the checkpoint says (a clone, or an
  // old untracked copy left behind by a checkout). The copy holds at most one interrupted
  // generation beyond the checkpoint; anything 64 MiB larger is not this run's file.
  const bool plain_short = !fs::exists(jsonl_path_) || fs::file_size(jsonl_path_) < c_.jsonl_bytes;
  if (plain_short && fs::exists(gz_path_)) {
    const std::size_t most = static_cast<std::size_t>(c_.jsonl_bytes) + (std::size_t{1} << 26);
    std::string restored = sim::gunzip(sim::read_file(gz_path_), gz_path_, most);
    if (restored.size() < c_.jsonl_bytes)
      throw std::runtime_error(
          fmt::format("{}: holds {} bytes of evaluations but the checkpoint recorded {}: the copy is older than the "
                      "checkpoint (from another commit of the run?); refusing to resume from it",
                      gz_path_, restored.size(), c_.jsonl_bytes));
    sim::write_file_atomic(jsonl_path_, restored);
  }
  const std::string jsonl = fs::exists(jsonl_path_) ? sim::read_file(jsonl_path_) : std::string();
  verify_cut(jsonl_path_, jsonl, c_.jsonl_bytes, done * static_cast<std::size_t>(config.population),
             "population lines per generation", [done](std::string_view line) {
               const Json e = Json::parse(line.begin(), line.end(), nullptr, false);
               if (!e.is_object() || !e.contains("generation") || !e.contains("phase")) return false;
               return e["generation"] == done && (e["phase"] == "train" || e["phase"] == "held_out");
             });
  check_kept_hash(jsonl_path_, std::string_view(jsonl).substr(0, c_.jsonl_bytes), c_.jsonl_hash);
  // A finished run whose files check out: nothing to redo (the checks above came first, so a
  // damaged checkpoint is refused even on a finished run).
  if (c_.state.generation >= static_cast<std::uint64_t>(config.generations) && c_.ga_toml == to_toml(config) &&
      fs::exists(path_in(dir_, "best.json"))) {
    complete_ = true;
    return;
  }
  truncate_to(csv_path_, c_.csv_bytes);
  truncate_to(jsonl_path_, c_.jsonl_bytes);
  refresh_gz();
  // best.json stays until the new answer replaces it (atomically): an interrupted extension
  // leaves the run with its previous answer, which says how many generations it covers.
  c_.ga_toml = to_toml(config);  // an extension is recorded from now on
}

void RunFolder::start_afresh() {
  if (has_checkpoint(dir_) && !spec_.replace)
    throw std::runtime_error(dir_ +
                             " already holds a run (checkpoint.json); pass --resume to "
                             "continue it, --replace to start afresh over it, or choose another --out");
  // Files of a run with no checkpoint cannot be resumed, but they are results (a copied or
  // committed run, a run whose checkpoint was removed): never overwritten unasked.
  if (const std::vector<std::string> files = run_files_in(dir_); !files.empty() && !spec_.replace) {
    std::string names;
    for (const std::string& f : files) names += (names.empty() ? "" : ", ") + f;
    throw std::runtime_error(
        fmt::format("{} already holds a run's files ({}) and no checkpoint.json to resume "
                    "from; pass --replace to overwrite them or choose another --out",
                    dir_, names));
  }
  c_.ga_toml = to_toml(spec_.ga);
  c_.seed = spec_.seed;
  c_.protocol_toml = spec_.protocol_toml;
  c_.engine = spec_.engine;
  c_.state = start(spec_.ga, spec_.seed);
  sim::write_file_atomic(csv_path_, csv_header(spec_.ga));
  sim::write_file_atomic(jsonl_path_, "");
  c_.csv_bytes = fs::file_size(csv_path_);
  c_.jsonl_bytes = 0;
  c_.csv_hash = sim::fnv1a64(csv_header(spec_.ga));
  c_.jsonl_hash = sim::fnv1a64("");
  refresh_gz();
  fs::remove(path_in(dir_, "best.json"));
  write_checkpoint(dir_, c_);
}

void RunFolder::append_generation(const GaState& state, const GenerationStats& stats,
                                  std::span<const fitness::Evaluation> evaluations) {
  const std::string lines = generation_lines(spec_.ga, state, stats, evaluations);
  const std::string row = csv_row(spec_.ga, stats, evaluations[stats.best], c_.simulations, c_.wall_seconds);
  c_.jsonl_bytes = append(jsonl_path_, lines);
  c_.jsonl_hash = sim::fnv1a64(lines, *c_.jsonl_hash);
  c_.csv_bytes = append(csv_path_, row);
  c_.csv_hash = sim::fnv1a64(row, *c_.csv_hash);
}

void RunFolder::commit() {
  refresh_gz();
  write_checkpoint(dir_, c_);
}

void RunFolder::append_held_out(std::span<const fitness::Evaluation> scored) {
  std::string lines;
  for (std::size_t i = 0; i < scored.size(); ++i) {
    Json j = evaluation_line(spec_.ga, "held_out", c_.state.generation, i, c_.last_top[i].genotype, scored[i]);
    j["training_fitness"] = oriented(c_.last_top[i].fitness, spec_.ga.direction);
    lines += j.dump() + "\n";
  }
  append(jsonl_path_, lines);
  refresh_gz();
}

void RunFolder::write_best(const RunOutcome& outcome, std::size_t reevaluated) {
  const bool simulated = spec_.engine != kProgramEngine;
  Json best = hall_json(spec_.ga, outcome.hall_of_fame.front(), simulated);
  best["generations"] = c_.state.generation;
  best["seed"] = spec_.seed;
  best["training_simulations"] = c_.simulations;
  best["held_out_simulations"] = outcome.held_out_simulations;
  if (simulated) {
    best["held_out_trials_per_variant"] = spec_.ga.held_out_trials;
  } else {
    best["engine"] = kProgramEngine;  // a simulation is one run of the program
    best["held_out_runs"] = spec_.ga.held_out_trials;
  }
  best["reevaluated"] = reevaluated;
  // Which way "best" was meant; absent: maximize (every paper run's best.json is as it was).
  if (spec_.ga.direction == Direction::minimize) best["direction"] = to_string(spec_.ga.direction);
  Json hall = Json::array();
  for (const HallOfFameEntry& h : outcome.hall_of_fame) hall.push_back(hall_json(spec_.ga, h, simulated));
  best["hall_of_fame"] = std::move(hall);
  sim::write_file_atomic(path_in(dir_, "best.json"), best.dump(2) + "\n");
}

// ---- The run's files, read by other commands ----

std::string program_toml(const ProgramObjective& p) {
  // Comments in the column the [ga] table's use.
  const auto line = [](std::string key_value, std::string_view comment) {
    key_value.resize(std::max<std::size_t>(key_value.size() + 1, 34), ' ');
    return key_value + "# " + std::string(comment) + "\n";
  };
  return line("[objective]", "any program as the objective (evolve --objective-command)") +
         "command = " + sim::toml_string(p.command) + "\n" +
         line(fmt::format("trials = {}", p.trials), "runs per evaluation in training; the fitness is their mean") +
         line("timeout = " + toml_real(p.timeout), "seconds a run may take before it is killed");
}

ProgramObjective parse_program_toml(std::string_view toml_text, const std::string& source) {
  return program_from(parse_toml_table(toml_text, source), source);
}

namespace {

ProgramObjective program_from(const toml::table& root, const std::string& source) {
  const toml::node* node = root.get("objective");
  if (node == nullptr) throw std::invalid_argument(fmt::format("{}: no [objective] table", source));
  const toml::table* table = node->as_table();
  if (table == nullptr) reject_run_field(source, "objective", *node, "must be a table ([objective])");
  for (const auto& [key, value] : *table)
    if (key.str() != "command" && key.str() != "trials" && key.str() != "timeout")
      reject_run_field(source, "objective." + std::string(key.str()), value,
                       "unknown key" + sim::did_you_mean(key.str(), {"command", "trials", "timeout"}) +
                           " (allowed in [objective]: command, trials, timeout)");
  ProgramObjective p;
  const toml::node* command = table->get("command");
  if (command == nullptr || !command->is_string() || command->as_string()->get().empty())
    throw std::invalid_argument(
        fmt::format("{}: objective.command: must be the program to run, a non-empty string", source));
  p.command = command->as_string()->get();
  if (const toml::node* trials = table->get("trials")) {
    const auto* value = trials->as_integer();
    if (value == nullptr || value->get() < 1 || value->get() > 10000)
      reject_run_field(source, "objective.trials", *trials, "must be a whole number in [1, 10000]");
    p.trials = static_cast<int>(value->get());
  }
  if (const toml::node* timeout = table->get("timeout")) {
    const std::optional<double> value = timeout->value<double>();
    if (!timeout->is_number() || !value || !std::isfinite(*value) || *value < 0.01 || *value > 604800.0)
      reject_run_field(source, "objective.timeout", *timeout, "must be a number of seconds in [0.01, 604800]");
    p.timeout = *value;
  }
  return p;
}

}  // namespace

std::string config_toml(const RunSpec& spec) {
  std::string out = "# swarmtune evolve: the resolved configuration of this run\n";
  // A program's [objective] table is written as program_toml made it, comments included.
  out += spec.engine == kProgramEngine ? spec.protocol_toml : fitness::readable_numbers(spec.protocol_toml);
  if (!out.empty() && out.back() != '\n') out += '\n';
  out += "\n";
  out += to_toml(spec.ga);
  out += "\n[run]\n";
  // TOML integers are signed 64-bit: a larger seed is written as a decimal string.
  out += spec.seed > static_cast<std::uint64_t>(std::numeric_limits<std::int64_t>::max())
             ? fmt::format("seed = \"{}\"\n", spec.seed)
             : fmt::format("seed = {}\n", spec.seed);
  out += fmt::format("engine = \"{}\"\n", spec.engine);
  out += fmt::format("deduplicate = {}                # equal genotypes evaluated once per generation\n",
                     spec.deduplicate ? "true" : "false");
  return out;
}

RunConfigFile parse_run_config(std::string_view toml_text, const std::string& source) {
  RunConfigFile file;
  const toml::table root = parse_toml_table(toml_text, source);
  if (root.contains("objective")) {
    // A program's run: [objective], the space ([ga], [[parameters]]) and [run]; no protocol.
    for (const auto& [key, value] : root)
      if (key.str() != "objective" && key.str() != "ga" && key.str() != "parameters" && key.str() != "run")
        reject_run_field(source, std::string(key.str()), value,
                         "a program's run file ([objective]) holds only [objective], [ga], [[parameters]] and "
                         "[run]; a protocol's keys belong to a simulator run");
    file.program = program_from(root, source);
    file.ga = ga_config_from_table(root, source, /*program_names=*/true);
  } else {
    file.protocol = fitness::protocol_from_table(root, source, /*run_tables=*/true);
    file.ga = ga_config_from_table(root, source);
  }
  const toml::node* node = root.get("run");
  if (node == nullptr) return file;
  const toml::table* run = node->as_table();
  if (run == nullptr) reject_run_field(source, "run", *node, "must be a table ([run])");
  for (const auto& [key, value] : *run)
    if (key.str() != "seed" && key.str() != "engine" && key.str() != "deduplicate")
      reject_run_field(source, "run." + std::string(key.str()), value,
                       "unknown key" + sim::did_you_mean(key.str(), {"seed", "engine", "deduplicate"}) +
                           " (allowed in [run]: seed, engine, deduplicate)");
  if (const toml::node* seed = run->get("seed")) {
    std::uint64_t value = 0;
    bool ok = false;
    if (const auto* i = seed->as_integer()) {
      ok = i->get() >= 0;
      value = static_cast<std::uint64_t>(i->get());
    } else if (const auto* text = seed->as_string()) {
      const std::string& t = text->get();
      const auto [end, error] = std::from_chars(t.data(), t.data() + t.size(), value);
      ok = !t.empty() && error == std::errc() && end == t.data() + t.size();
    }
    if (!ok)
      reject_run_field(source, "run.seed", *seed,
                       "must be a whole number in [0, 18446744073709551615] (a decimal string "
                       "above 9223372036854775807)");
    file.seed = value;
  }
  if (const toml::node* engine = run->get("engine")) {
    if (!engine->is_string()) reject_run_field(source, "run.engine", *engine, "must be a string (robot, model, ssa)");
    file.engine = engine->as_string()->get();
    if (file.program.has_value() != (*file.engine == kProgramEngine))
      reject_run_field(source, "run.engine", *engine,
                       file.program ? "must be \"program\" in a file with an [objective] table"
                                    : "\"program\" needs an [objective] table (the program to run)");
  }
  // A program's runs share their seeds across a generation, as common random numbers do.
  const bool common_random_numbers = file.program.has_value() || file.protocol.common_random_numbers;
  if (const toml::node* dedup = run->get("deduplicate")) {
    if (!dedup->is_boolean()) reject_run_field(source, "run.deduplicate", *dedup, "must be true or false");
    file.deduplicate = dedup->as_boolean()->get();
    if (*file.deduplicate != common_random_numbers)
      reject_run_field(source, "run.deduplicate", *dedup,
                       fmt::format("disagrees with common_random_numbers = {}: equal genotypes are "
                                   "evaluated once exactly when every genotype sees the same trials",
                                   common_random_numbers));
  }
  return file;
}

bool has_checkpoint(const std::string& out_dir) { return fs::exists(path_in(out_dir, "checkpoint.json")); }

std::vector<std::string> run_files_in(const std::string& out_dir) {
  std::vector<std::string> found;
  const auto holds = [&](const char* name) {
    std::error_code ec;
    return fs::exists(path_in(out_dir, name), ec);
  };
  for (const char* name : {"checkpoint.json", "config.toml", "best.json"})
    if (holds(name)) found.emplace_back(name);
  // What a run killed before its first checkpoint leaves (a header, an empty log) is no result.
  if (holds("generations.csv")) {
    const std::string csv = sim::read_file(path_in(out_dir, "generations.csv"));
    const std::size_t end = csv.find('\n');
    if (end != std::string::npos && end + 1 < csv.size()) found.emplace_back("generations.csv");
  }
  if (holds("evaluations.jsonl") && fs::file_size(path_in(out_dir, "evaluations.jsonl")) > 0)
    found.emplace_back("evaluations.jsonl");
  if (holds("evaluations.jsonl.gz")) {
    const std::string gz = path_in(out_dir, "evaluations.jsonl.gz");
    try {
      (void)sim::gunzip(sim::read_file(gz), gz, 0);  // a gzip of nothing
    } catch (const std::runtime_error&) {
      found.emplace_back("evaluations.jsonl.gz");
    }
  }
  return found;
}

StoredRun read_stored_run(const std::string& out_dir) {
  if (!has_checkpoint(out_dir))
    throw std::runtime_error("no checkpoint.json in " + out_dir + " to resume; run without --resume");
  const Checkpoint c = read_checkpoint(out_dir);
  return {parse_ga_config(c.ga_toml, out_dir + "/checkpoint.json", c.engine == kProgramEngine), c.seed, c.protocol_toml,
          c.engine, c.state.generation};
}

StoredRun parse_stored_run(std::string_view checkpoint_text, const std::string& path) {
  const Checkpoint c = parse_checkpoint(checkpoint_text, path);
  return {parse_ga_config(c.ga_toml, path, c.engine == kProgramEngine), c.seed, c.protocol_toml, c.engine,
          c.state.generation};
}

fitness::Candidate parse_best_json(std::string_view text, const std::string& path, const GaConfig& space) {
  Json best;
  try {
    best = Json::parse(text);
  } catch (const nlohmann::json::exception& e) {
    throw std::invalid_argument(fmt::format("{}: not a JSON file ({})", path, e.what()));
  }
  if (!best.is_object()) throw std::invalid_argument(fmt::format("{}: not a JSON object", path));
  const auto number = [&](const char* key) {
    const auto it = best.find(key);
    if (it == best.end()) throw std::invalid_argument(fmt::format("{}: no {} in it", path, key));
    if (!it->is_number() || !std::isfinite(it->get<double>()))
      throw std::invalid_argument(fmt::format("{}: {} = {}: must be a finite number", path, key, it->dump()));
    return it->get<double>();
  };
  fitness::Candidate candidate;
  if (is_paper_space(space)) {
    candidate.theta = number("theta");
    candidate.rho = number("rho");
  }
  for (const Parameter& p : space.declared) {
    if (p.type != ParameterType::categorical) {
      candidate.extra.push_back({p.name, number(p.name.c_str())});
      continue;
    }
    const auto it = best.find(p.name);
    if (it == best.end()) throw std::invalid_argument(fmt::format("{}: no {} in it", path, p.name));
    const auto choice =
        it->is_string() ? std::find(p.choices.begin(), p.choices.end(), it->get<std::string>()) : p.choices.end();
    if (choice == p.choices.end())
      throw std::invalid_argument(
          fmt::format("{}: {} = {}: must be one of the parameter's choices", path, p.name, sim::one_line(it->dump())));
    candidate.extra.push_back({p.name, static_cast<double>(choice - p.choices.begin()), *choice});
  }
  return candidate;
}

std::vector<std::vector<double>> parse_population_csv(std::string_view text, const std::string& path,
                                                      const GaConfig& space) {
  std::vector<std::string> header;
  std::vector<std::vector<double>> points;
  std::size_t number = 0;
  for (std::size_t start = 0; start < text.size();) {
    const std::size_t end = std::min(text.find('\n', start), text.size());
    std::string_view line = text.substr(start, end - start);
    start = end + 1;
    ++number;
    if (line.ends_with('\r')) line.remove_suffix(1);  // a file saved with CRLF line ends
    if (line.find_first_not_of(" \t") == std::string_view::npos) continue;
    const std::vector<std::string_view> fields = sim::csv_fields(line);
    const std::vector<std::string> cells(fields.begin(), fields.end());
    if (header.empty()) {
      header = cells;
      continue;
    }
    const std::string where = fmt::format("{}: line {}", path, number);
    if (cells.size() != header.size())
      throw std::invalid_argument(fmt::format("{}: {} values for the header's {} names ({})", where, cells.size(),
                                              header.size(), fmt::join(header, ",")));
    std::vector<NamedValue> given;
    for (std::size_t i = 0; i < cells.size(); ++i) {
      NamedValue v{header[i], cells[i], std::nullopt, cells[i]};
      char* stop = nullptr;
      const double x = std::strtod(cells[i].c_str(), &stop);
      if (!cells[i].empty() && stop == cells[i].c_str() + cells[i].size()) v.number = x;
      given.push_back(std::move(v));
    }
    points.push_back(named_point(space, given, where));
  }
  if (header.empty())
    throw std::invalid_argument(
        fmt::format("{}: empty: want a header of the space's names ({}), "
                    "then one point per line",
                    path, fmt::join(parameter_names(space), ",")));
  if (points.empty()) throw std::invalid_argument(fmt::format("{}: no point after its header", path));
  return points;
}

std::vector<std::vector<double>> read_initial_points(const std::string& path, const GaConfig& space) {
  std::string text;
  try {
    text = sim::read_file(path, sim::kMaxSettingsBytes);
  } catch (const std::runtime_error& e) {  // cannot be read
    throw std::invalid_argument(e.what());
  }
  const std::size_t first = text.find_first_not_of(" \t\r\n");
  if (first == std::string::npos || text[first] != '{') return parse_population_csv(text, path, space);
  // A best.json: its answer's point, in the space's order.
  const fitness::Candidate c = parse_best_json(text, path, space);
  std::vector<double> point;
  if (is_paper_space(space)) point = {c.theta, c.rho};
  for (const fitness::Setting& s : c.extra) point.push_back(s.value);
  check_point(space, point, path);
  return {point};
}

}  // namespace swarmtune::ga
