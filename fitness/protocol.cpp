#include "fitness/protocol.h"
#include "fitness/protocol_toml.h"

#include <charconv>
#include <cmath>
#include <set>
#include <sstream>
#include <stdexcept>

#include <fmt/format.h>
#include <toml++/toml.h>

#include "sim/io.h"
#include "sim/readings.h"

namespace swarmtune::fitness {

namespace {

// The paper's protocol, word for word the same as experiments/protocols/paper.toml (a test holds
// the two together). Resource placement is random per trial (no x, y): the paper does not say.
constexpr std::string_view kPaperProtocol =
    R"(# The paper's GA evaluation protocol (Campo et al. 2011, "Parameters tuning"): 10 robots in a
# 1 m arena for 3600 s with a 0.25 m target resource; 50 trials beside a larger 0.3 m resource and
# 50 beside a smaller 0.2 m one. Resources are placed at random per trial (no x, y given). The
# simulator's readings where the paper is silent are the calibrated ones (sim/readings.h, fitted to
# the paper's figures: results/calibration/), with their θ = 1 and ρ*; paper_present.toml is the
# same protocol on the readings before the calibration.
name = "paper"
common_random_numbers = true   # every genotype of one generation sees the same trial seeds

[choice]
quorum = 0.5                   # a resource holding more than half the robots is a choice
episode = "longest"            # the trial's choice is its longest episode (ties: the earliest)

# The base scenario; each variant overrides keys of it (its `resources` replace these).
[scenario]
readings = "calibrated"        # applied first; the keys below override it
robots = 10
arena_radius = 1.0             # m
duration = 3600.0              # s, the paper's T
sample_period = 1.0            # s, occupancy trace

[scenario.controller]          # θ = 1 and ρ* from the readings; a candidate's θ, ρ replace them
decision_period = 30.0         # s

[[variants]]
name = "larger"
trials = 50

[[variants.resources]]
radius = 0.25                  # m, the target
target = true

[[variants.resources]]
radius = 0.3                   # m, larger than the target

[[variants]]
name = "smaller"
trials = 50

[[variants.resources]]
radius = 0.25
target = true

[[variants.resources]]
radius = 0.2                   # m, smaller than the target
)";

constexpr int kMaxTrials = 1'000'000;
constexpr long long kMaxTotalTrials = 10'000'000;  // simulations per evaluation, all variants

[[noreturn]] void fail(const std::string& source, const toml::node* node, const std::string& what) {
  if (node != nullptr && node->source().begin.line > 0)
    throw std::invalid_argument(fmt::format("{}:{}: {}", source, node->source().begin.line, what));
  throw std::invalid_argument(fmt::format("{}: {}", source, what));
}

std::string type_name(const toml::node& node) {
  switch (node.type()) {
    case toml::node_type::table: return "a table";
    case toml::node_type::array: return "an array";
    case toml::node_type::string: return "a string";
    case toml::node_type::integer: return "an integer";
    case toml::node_type::floating_point: return "a number";
    case toml::node_type::boolean: return "a boolean";
    default: return "a date or time";
  }
}

std::string text_of(const toml::node& node) {
  if (const auto* s = node.as_string()) return "\"" + s->get() + "\"";
  if (node.is_table()) return "(a table)";
  if (node.is_array()) return "(an array)";
  std::ostringstream os;
  node.visit([&](const auto& value) { os << value; });
  return os.str();
}

void check_keys(const toml::table& table, std::initializer_list<std::string_view> allowed, const std::string& where,
                const std::string& source) {
  for (const auto& [key, value] : table) {
    bool known = false;
    for (std::string_view name : allowed) known = known || key.str() == name;
    if (known) continue;
    std::string list;
    std::vector<std::string> names;
    for (std::string_view name : allowed) {
      list += (list.empty() ? "" : ", ") + std::string(name);
      names.emplace_back(name);
    }
    fail(source, &value,
         fmt::format("unknown key '{}{}'{} (allowed here: {})", where, key.str(), sim::did_you_mean(key.str(), names),
                     list));
  }
}

std::string get_string(const toml::node& node, const std::string& field, const std::string& source) {
  if (const auto* s = node.as_string()) return s->get();
  fail(source, &node, fmt::format("{} = {}: must be a string, not {}", field, text_of(node), type_name(node)));
}

double get_number(const toml::node& node, const std::string& field, const std::string& source) {
  if (const auto* f = node.as_floating_point()) return sim::toml_number(f->get());
  if (const auto* i = node.as_integer()) return static_cast<double>(i->get());
  fail(source, &node, fmt::format("{} = {}: must be a number, not {}", field, text_of(node), type_name(node)));
}

bool get_bool(const toml::node& node, const std::string& field, const std::string& source) {
  if (const auto* b = node.as_boolean()) return b->get();
  fail(source, &node, fmt::format("{} = {}: must be true or false, not {}", field, text_of(node), type_name(node)));
}

int get_trials(const toml::node& node, const std::string& field, const std::string& source) {
  const auto* i = node.as_integer();
  if (i == nullptr)
    fail(source, &node,
         fmt::format("{} = {}: must be an integer in [1, {}], not {}", field, text_of(node), kMaxTrials,
                     type_name(node)));
  if (i->get() < 1 || i->get() > kMaxTrials)
    fail(source, &node, fmt::format("{} = {}: must be in [1, {}]", field, i->get(), kMaxTrials));
  return static_cast<int>(i->get());
}

// `overrides` laid over `base`: tables merge key by key (so [variants.controller] rho = 10
// changes only ρ), everything else — values and arrays, `resources` included — replaces.
void merge_into(toml::table& base, const toml::table& overrides) {
  for (const auto& [key, value] : overrides) {
    auto* existing = base.get(key);
    if (existing != nullptr && existing->is_table() && value.is_table()) {
      merge_into(*existing->as_table(), *value.as_table());
    } else {
      base.insert_or_assign(key, value);
    }
  }
}

std::string to_toml_text(const toml::table& table) {
  std::ostringstream os;
  os << toml::toml_formatter(table, toml::toml_formatter::default_flags & ~toml::format_flags::indentation);
  return os.str();
}

std::string scenario_name(const std::string& protocol, const std::string& variant) { return protocol + "/" + variant; }

}  // namespace

void validate(const Protocol& protocol) {
  if (protocol.name.empty()) throw std::invalid_argument("protocol name = \"\": must not be empty");
  if (protocol.variants.empty())
    throw std::invalid_argument(
        fmt::format("protocol {}: variants is empty: at least one scenario variant is needed", protocol.name));
  validate(protocol.choice);
  std::set<std::string> names;
  long long total = 0;  // simulations per evaluation; total_trials() returns an int
  for (std::size_t i = 0; i < protocol.variants.size(); ++i) {
    const Variant& v = protocol.variants[i];
    if (v.name.empty())
      throw std::invalid_argument(
          fmt::format("protocol {}: variants[{}].name = \"\": must not be empty", protocol.name, i));
    if (!names.insert(v.name).second)
      throw std::invalid_argument(
          fmt::format("protocol {}: variants[{}].name = \"{}\": used twice; variant names must be unique",
                      protocol.name, i, v.name));
    // A variant's name is a column of the landscape CSV (fitness_NAME), a key of every JSON
    // evaluation and the first half of an irace instance (NAME/TRIAL): a comma, a quote, a slash
    // or a line break would split or break those.
    if (v.name.size() > 64 ||
        v.name.find_first_not_of("abcdefghijklmnopqrstuvwxyzABCDEFGHIJKLMNOPQRSTUVWXYZ0123456789_-.") !=
            std::string::npos)
      throw std::invalid_argument(fmt::format(
          "protocol {}: variants[{}].name: variant name '{}' cannot be an irace instance name or a CSV column "
          "(fitness_NAME): use 1 to 64 letters, digits, '_', '-' and '.'",
          protocol.name, i, sim::one_line(v.name)));
    if (v.trials < 1 || v.trials > kMaxTrials)
      throw std::invalid_argument(fmt::format("protocol {}: variant {}: trials = {}: must be in [1, {}]", protocol.name,
                                              v.name, v.trials, kMaxTrials));
    try {
      sim::validate(v.scenario);
    } catch (const std::invalid_argument& e) {
      throw std::invalid_argument(fmt::format("protocol {}: variant {}: {}", protocol.name, v.name, e.what()));
    }
    total += v.trials;
    if (total > kMaxTotalTrials)
      throw std::invalid_argument(
          fmt::format("protocol {}: variants: {} variants with these trial counts need {} or more simulations per "
                      "evaluation: at most {}",
                      protocol.name, protocol.variants.size(), total, kMaxTotalTrials));
    // c, the fraction of choices that are the target, needs a target; without one every
    // fitness would be 0.
    if (v.scenario.target_index() < 0)
      throw std::invalid_argument(
          fmt::format("protocol {}: variant {}: resources: no resource has target = true; the fitness needs "
                      "exactly one target",
                      protocol.name, v.name));
  }
}

namespace {

toml::table parse_text(std::string_view toml_text, const std::string& source) {
  try {
    return toml::parse(toml_text, source);
  } catch (const toml::parse_error& e) {
    throw std::invalid_argument(
        fmt::format("{}:{}: {}", source, e.source().begin.line, sim::one_line(e.description())));
  }
}

}  // namespace

Protocol protocol_from_table(toml::table root, const std::string& source, bool run_tables) {
  root.erase("parameters");  // a parameter space ([[parameters]]), read by ga::parse_ga_config
  if (run_tables) {
    root.erase("ga");  // an evolve run's own tables, read by ga::parse_run_config
    root.erase("run");
  } else {
    for (const char* key : {"ga", "run"})
      if (const auto* node = root.get(key))
        fail(source, node,
             fmt::format("[{}] is an evolve run's setting (its config.toml), not a protocol key: "
                         "give this file to swarmtune evolve, or remove [ga] and [run]",
                         key));
  }
  check_keys(root, {"name", "common_random_numbers", "choice", "scenario", "variants"}, "", source);

  Protocol protocol;
  protocol.name = "protocol";
  if (const auto* node = root.get("name")) protocol.name = get_string(*node, "name", source);
  if (const auto* node = root.get("common_random_numbers"))
    protocol.common_random_numbers = get_bool(*node, "common_random_numbers", source);

  if (const auto* node = root.get("choice")) {
    const auto* choice = node->as_table();
    if (choice == nullptr) fail(source, node, fmt::format("choice must be a table, not {}", type_name(*node)));
    check_keys(*choice, {"quorum", "episode"}, "choice.", source);
    if (const auto* q = choice->get("quorum")) protocol.choice.quorum = get_number(*q, "choice.quorum", source);
    if (const auto* e = choice->get("episode")) {
      try {
        protocol.choice.episode = parse_episode_rule(get_string(*e, "choice.episode", source), "choice.episode");
      } catch (const std::invalid_argument& error) {
        fail(source, e, error.what());
      }
    }
    try {
      validate(protocol.choice);
    } catch (const std::invalid_argument& error) {
      fail(source, choice->get("quorum"), error.what());
    }
  }

  toml::table base;
  if (const auto* node = root.get("scenario")) {
    if (!node->is_table()) fail(source, node, fmt::format("scenario must be a table, not {}", type_name(*node)));
    base = *node->as_table();
  }

  const auto* variants_node = root.get("variants");
  if (variants_node == nullptr)
    fail(source, nullptr, "variants: missing; give at least one [[variants]] with a name and trials");
  const auto* variants = variants_node->as_array();
  if (variants == nullptr || !variants->is_array_of_tables() || variants->empty())
    fail(source, variants_node, "variants must be a non-empty array of tables ([[variants]])");

  std::set<std::string> names;
  for (std::size_t i = 0; i < variants->size(); ++i) {
    const auto& table = *variants->get(i)->as_table();
    const std::string where = fmt::format("variants[{}]", i);
    Variant variant;
    const auto* name_node = table.get("name");
    if (name_node == nullptr) fail(source, &table, where + ".name: missing; every variant is named");
    variant.name = get_string(*name_node, where + ".name", source);
    if (variant.name.empty()) fail(source, name_node, where + ".name = \"\": must not be empty");
    if (!names.insert(variant.name).second)
      fail(source, name_node,
           fmt::format("{}.name = \"{}\": used twice; variant names must be unique", where, variant.name));
    if (const auto* trials = table.get("trials"))
      variant.trials = get_trials(*trials, fmt::format("variant {}: trials", variant.name), source);

    // Everything else is a scenario key; the scenario parser rejects the unknown ones.
    toml::table overrides = table;
    overrides.erase("name");
    overrides.erase("trials");
    toml::table merged = base;
    merge_into(merged, overrides);
    merged.erase("name");  // a variant's scenario is named after the protocol and the variant
    variant.scenario = sim::parse_scenario(to_toml_text(merged), source + " variant " + variant.name);
    variant.scenario.name = scenario_name(protocol.name, variant.name);
    protocol.variants.push_back(std::move(variant));
  }

  try {
    validate(protocol);
  } catch (const std::invalid_argument& e) {
    throw std::invalid_argument(fmt::format("{}: {}", source, e.what()));
  }
  return protocol;
}

Protocol parse_protocol(std::string_view toml_text, const std::string& source) {
  return protocol_from_table(parse_text(toml_text, source), source, false);
}

Protocol parse_run_protocol(std::string_view toml_text, const std::string& source) {
  return protocol_from_table(parse_text(toml_text, source), source, true);
}

Protocol load_protocol(const std::string& path) {
  return parse_protocol(sim::read_file(path, sim::kMaxSettingsBytes), path);
}

Protocol paper_protocol() { return parse_protocol(kPaperProtocol, "built-in paper protocol"); }

std::string_view paper_protocol_toml() { return kPaperProtocol; }

Protocol paper_present_protocol() {
  Protocol p = paper_protocol();
  p.name = "paper_present";
  for (Variant& v : p.variants) {
    sim::apply_readings(v.scenario, "present");
    v.scenario.name = scenario_name(p.name, v.name);
  }
  return p;
}

// Every variant written out in full (the resolved scenario with all defaults), with no base
// [scenario]: parse_protocol(protocol_to_toml(p)) gives p back.
std::string protocol_to_toml(const Protocol& protocol) {
  toml::table root;
  root.insert("name", protocol.name);
  root.insert("common_random_numbers", protocol.common_random_numbers);
  toml::table choice;
  choice.insert("quorum", protocol.choice.quorum);
  choice.insert("episode", to_string(protocol.choice.episode));
  root.insert("choice", std::move(choice));
  toml::array variants;
  for (const Variant& v : protocol.variants) {
    toml::table table;
    table.insert("name", v.name);
    table.insert("trials", v.trials);
    const std::string scenario_text = sim::scenario_to_toml(v.scenario);
    toml::table scenario = toml::parse(std::string_view(scenario_text), std::string_view("scenario_to_toml"));
    scenario.erase("name");
    merge_into(table, scenario);
    variants.push_back(std::move(table));
  }
  root.insert("variants", std::move(variants));
  return to_toml_text(root);
}

namespace {

bool number_char(char c) {
  return (c >= '0' && c <= '9') || c == '.' || c == 'e' || c == 'E' || c == '+' || c == '-' || c == '_';
}

// A float literal of toml++'s (17 significant digits) in its shortest round-trip form; anything
// else (integers, and what does not parse whole) unchanged.
std::string shortest_float(std::string_view token) {
  if (token.find_first_of(".eE") == std::string_view::npos || token.find('_') != std::string_view::npos)
    return std::string(token);
  double value = 0.0;
  const char* first = token.data() + (token.front() == '+' ? 1 : 0);
  const auto [end, error] = std::from_chars(first, token.data() + token.size(), value);
  if (error != std::errc() || end != token.data() + token.size() || !std::isfinite(value)) return std::string(token);
  std::string text = fmt::format("{}", value);                      // shortest round-trip
  if (text.find_first_of(".e") == std::string::npos) text += ".0";  // stays a float
  return text;
}

}  // namespace

std::string readable_numbers(std::string_view toml_text) {
  std::string out;
  out.reserve(toml_text.size());
  std::size_t i = 0;
  while (i < toml_text.size()) {
    // One line: copied up to its '=', then its value scanned for number literals outside
    // strings and comments. Table headers have no '=' outside strings.
    std::size_t eol = toml_text.find('\n', i);
    if (eol == std::string_view::npos) eol = toml_text.size();
    const std::string_view line = toml_text.substr(i, eol - i);
    char quote = 0;
    bool value = false;
    for (std::size_t k = 0; k < line.size();) {
      const char c = line[k];
      if (quote) {
        out += c;
        if (c == '\\' && quote == '"' && k + 1 < line.size()) out += line[++k];
        else if (c == quote) quote = 0;
        ++k;
      } else if (c == '"' || c == '\'') {
        quote = c;
        out += c;
        ++k;
      } else if (c == '#') {
        out += line.substr(k);
        break;
      } else if (c == '=') {
        value = true;
        out += c;
        ++k;
      } else if (value && number_char(c) &&
                 (k == 0 || std::string_view(" [,={").find(line[k - 1]) != std::string_view::npos)) {
        std::size_t e = k;
        while (e < line.size() && number_char(line[e])) ++e;
        const bool delimited = e == line.size() || std::string_view(" ,]}").find(line[e]) != std::string_view::npos;
        out += delimited ? shortest_float(line.substr(k, e - k)) : std::string(line.substr(k, e - k));
        k = e;
      } else {
        out += c;
        ++k;
      }
    }
    if (eol < toml_text.size()) out += '\n';
    i = eol + 1;
  }
  return out;
}

void override_trials(Protocol& protocol, int trials) {
  if (trials < 1 || trials > kMaxTrials)
    throw std::invalid_argument(
        fmt::format("trials = {}: must be in [1, {}] (trials per variant)", trials, kMaxTrials));
  for (Variant& v : protocol.variants) v.trials = trials;
}

int total_trials(const Protocol& protocol) {
  int total = 0;
  for (const Variant& v : protocol.variants) total += v.trials;
  return total;
}

}  // namespace swarmtune::fitness
