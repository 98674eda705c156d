#include "ga/config.h"
#include "ga/config_toml.h"

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <limits>
#include <optional>
#include <sstream>
#include <set>
#include <stdexcept>
#include <type_traits>

#include <fmt/format.h>
#include <toml++/toml.h>
#include "sim/io.h"
#include "sim/scenario.h"

namespace swarmtune::ga {
namespace {

[[noreturn]] void reject(std::string_view field, const std::string& value, std::string_view allowed) {
  throw std::invalid_argument(fmt::format("ga.{} = {}: {}", field, value, allowed));
}

void check_int(std::string_view field, int value, int lo, int hi) {
  if (value < lo || value > hi)
    reject(field, std::to_string(value), fmt::format("must be an integer in [{}, {}]", lo, hi));
}

void check_real(std::string_view field, double value, double lo, double hi, bool open_high = false) {
  const bool ok = std::isfinite(value) && value >= lo && (open_high ? value < hi : value <= hi);
  if (!ok)
    reject(field, fmt::format("{}", value),
           fmt::format("must be a number in [{}, {}{}", lo, hi, open_high ? ")" : "]"));
}

int rounded_count(double fraction, int population) {
  // Nearest integer, halves up; the 1e-9 keeps 0.5 × 2 from landing below 1 through rounding.
  return static_cast<int>(std::floor(fraction * population + 0.5 + 1e-9));
}

}  // namespace

std::string toml_real(double value) {
  std::string text = fmt::format("{}", value);
  if (text.find_first_of(".eEn") == std::string::npos) text += ".0";
  return text;
}

int elite_count(const GaConfig& config) { return rounded_count(config.elite_fraction, config.population); }

int parent_count(const GaConfig& config) { return rounded_count(config.parent_fraction, config.population); }

void validate(const GaConfig& c) {
  check_int("population", c.population, 2, 1'000'000);
  check_int("generations", c.generations, 1, 100'000'000);
  check_real("elite_fraction", c.elite_fraction, 0.0, 1.0, true);
  if (elite_count(c) >= c.population)
    reject("elite_fraction", fmt::format("{}", c.elite_fraction),
           fmt::format("clones {} of {} genotypes; at least one child must be bred", elite_count(c), c.population));
  check_real("parent_fraction", c.parent_fraction, 0.0, 1.0);
  if (parent_count(c) < 1)
    reject("parent_fraction", fmt::format("{}", c.parent_fraction),
           fmt::format("selects no parent out of {} genotypes; need round(fraction × population) >= 1", c.population));
  check_real("mutation_probability", c.mutation_probability, 0.0, 1.0);
  check_real("reinit_probability", c.reinit_probability, 0.0, 1.0);
  if (c.mutation_probability + c.reinit_probability > 1.0)
    reject("reinit_probability", fmt::format("{}", c.reinit_probability),
           fmt::format("mutation_probability + reinit_probability = {} must be <= 1 (exclusive "
                       "events per gene)",
                       c.mutation_probability + c.reinit_probability));
  const double big = std::numeric_limits<double>::max();
  check_real("sigma_theta", c.sigma_theta, 0.0, big);
  check_real("sigma_rho_gene", c.sigma_rho_gene, 0.0, big);
  check_real("bounds.theta_min", c.bounds.theta_min, 0.0, 1.0);
  check_real("bounds.theta_max", c.bounds.theta_max, c.bounds.theta_min, 1.0);
  if (c.rho_encoding == RhoEncoding::log10) {
    // log10 ρ: 10^±300 stays finite; ρ = 10^g is > 0 whatever g is.
    check_real("bounds.rho_gene_min", c.bounds.rho_gene_min, -300.0, 300.0);
    check_real("bounds.rho_gene_max", c.bounds.rho_gene_max, c.bounds.rho_gene_min, 300.0);
  } else {
    check_real("bounds.rho_gene_min", c.bounds.rho_gene_min, 0.0, 1e300);
    check_real("bounds.rho_gene_max", c.bounds.rho_gene_max, c.bounds.rho_gene_min, 1e300);
  }
  check_int("held_out_trials", c.held_out_trials, 1, 100'000'000);
  check_int("reevaluate_top", c.reevaluate_top, 1, c.population);
  check_int("hall_of_fame", c.hall_of_fame, 1, c.reevaluate_top);
  if (c.direction == Direction::minimize && !c.program_names)
    reject("direction", "\"minimize\"",
           "the paper's fitness is maximised; only a program's objective (--objective-command with --space) may be "
           "minimised");
  if (dimension(c) > kMaxParameters)
    throw std::invalid_argument(fmt::format("parameters: {} parameters{}: at most {}", dimension(c),
                                            is_paper_space(c) ? " (theta and rho included)" : "", kMaxParameters));
  for (std::size_t i = 0; i < c.declared.size(); ++i) {
    const Parameter& p = c.declared[i];
    validate(p, fmt::format("parameters[{}] ({})", i, p.name), c.program_names);
    for (std::size_t j = 0; j < i; ++j)
      if (c.declared[j].name == p.name)
        throw std::invalid_argument(
            fmt::format("parameters[{}].name = \"{}\": declared twice (also parameters[{}])", i, p.name, j));
  }
  if (c.initial.size() > static_cast<std::size_t>(c.population))
    reject("initial", fmt::format("({} points)", c.initial.size()),
           fmt::format("at most population = {} points start generation 0", c.population));
  for (std::size_t i = 0; i < c.initial.size(); ++i) check_point(c, c.initial[i], fmt::format("ga.initial[{}]", i));
}

void check_point(const GaConfig& c, std::span<const double> values, const std::string& where) {
  const std::vector<Parameter> space = parameters(c);
  if (values.size() != space.size())
    throw std::invalid_argument(
        fmt::format("{}: {} values for the space's {} parameters", where, values.size(), space.size()));
  for (std::size_t i = 0; i < space.size(); ++i) {
    const Parameter& p = space[i];
    const double v = values[i];
    if (p.type == ParameterType::categorical) {
      if (!(v >= 0.0 && v < static_cast<double>(p.choices.size()) && v == std::floor(v)))
        throw std::invalid_argument(
            fmt::format("{}: {} = {}: must be one of its choices ({})", where, p.name, v, fmt::join(p.choices, ", ")));
      continue;
    }
    // In range as a value, or as a gene (the paper's ρ bounds are 10^gene, which may be an ulp off).
    const bool in_range =
        std::isfinite(v) && ((v >= p.lo && v <= p.hi) || (p.gene(v) >= p.gene_lo() && p.gene(v) <= p.gene_hi()));
    if (!in_range || (p.type == ParameterType::integer && v != std::round(v)))
      throw std::invalid_argument(fmt::format("{}: {} = {}: must be {} in its range [{}, {}]", where, p.name, v,
                                              p.type == ParameterType::integer ? "a whole number" : "a number", p.lo,
                                              p.hi));
  }
}

std::vector<double> named_point(const GaConfig& c, std::span<const NamedValue> given, const std::string& where) {
  const std::vector<Parameter> space = parameters(c);
  const std::vector<std::string> names = parameter_names(c);
  const std::string all = fmt::format("{}", fmt::join(names, ", "));
  std::vector<std::optional<double>> values(space.size());
  for (const NamedValue& g : given) {
    const auto it = std::find(names.begin(), names.end(), g.name);
    if (it == names.end())
      throw std::invalid_argument(
          fmt::format("{}: {} = {}: no parameter '{}' in the space (names: {})", where, g.name, g.shown, g.name, all));
    const auto i = static_cast<std::size_t>(it - names.begin());
    if (values[i]) throw std::invalid_argument(fmt::format("{}: {} is given twice", where, g.name));
    const Parameter& p = space[i];
    if (p.type == ParameterType::categorical) {
      const auto choice = g.choice ? std::find(p.choices.begin(), p.choices.end(), *g.choice) : p.choices.end();
      if (choice == p.choices.end())
        throw std::invalid_argument(fmt::format("{}: {} = {}: must be one of its choices ({})", where, p.name, g.shown,
                                                fmt::join(p.choices, ", ")));
      values[i] = static_cast<double>(choice - p.choices.begin());
      continue;
    }
    if (!g.number)
      throw std::invalid_argument(fmt::format("{}: {} = {}: must be {} in its range [{}, {}]", where, p.name, g.shown,
                                              p.type == ParameterType::integer ? "a whole number" : "a number", p.lo,
                                              p.hi));
    values[i] = *g.number;
  }
  std::vector<double> point;
  for (std::size_t i = 0; i < space.size(); ++i) {
    if (!values[i])
      throw std::invalid_argument(
          fmt::format("{}: no value for {} (a point gives every parameter of the space: {})", where, names[i], all));
    point.push_back(*values[i]);
  }
  check_point(c, point, where);
  return point;
}

std::string to_toml(const GaConfig& c) {
  // One "key = value" per line, comments aligned in one column.
  std::string out = "[ga]\n";
  auto line = [&out](std::string key_value, std::string_view comment = {}) {
    if (!comment.empty()) {
      key_value.resize(std::max<std::size_t>(key_value.size() + 1, 34), ' ');
      key_value += "# ";
      key_value += comment;
    }
    out += key_value + "\n";
  };
  line(fmt::format("population = {}", c.population));
  line(fmt::format("generations = {}", c.generations));
  line(fmt::format("elite_fraction = {}", toml_real(c.elite_fraction)),
       fmt::format("{} clones (nearest integer of fraction × population)", elite_count(c)));
  line(fmt::format("parent_fraction = {}", toml_real(c.parent_fraction)),
       fmt::format("parents drawn uniformly from the best {}", parent_count(c)));
  line(fmt::format("mutation_probability = {}", toml_real(c.mutation_probability)), "per gene");
  line(fmt::format("reinit_probability = {}", toml_real(c.reinit_probability)), "per gene, exclusive with mutation");
  line(fmt::format("sigma_theta = {}", toml_real(c.sigma_theta)));
  line(fmt::format("sigma_rho_gene = {}", toml_real(c.sigma_rho_gene)), "in gene units");
  line(fmt::format("rho_encoding = \"{}\"", to_string(c.rho_encoding)),
       c.rho_encoding == RhoEncoding::log10 ? "gene = log10 rho" : "gene = rho");
  line(fmt::format("held_out_trials = {}", c.held_out_trials),
       c.program_names ? "runs of the program per finalist" : "per protocol variant");
  line(fmt::format("reevaluate_top = {}", c.reevaluate_top), "distinct best of the last generation");
  line(fmt::format("hall_of_fame = {}", c.hall_of_fame));
  if (c.direction == Direction::minimize) line("direction = \"minimize\"", "lower is better; absent: maximize");
  out += "\n[ga.bounds]\n";
  line(fmt::format("theta_min = {}", toml_real(c.bounds.theta_min)));
  line(fmt::format("theta_max = {}", toml_real(c.bounds.theta_max)));
  line(fmt::format("rho_gene_min = {}", toml_real(c.bounds.rho_gene_min)));
  line(fmt::format("rho_gene_max = {}", toml_real(c.bounds.rho_gene_max)));
  const std::vector<Parameter> space = parameters(c);
  for (const std::vector<double>& point : c.initial) {
    out += "\n";
    line("[[ga.initial]]", "a point of generation 0 (evolve --from)");
    for (std::size_t i = 0; i < space.size() && i < point.size(); ++i) {
      const Parameter& p = space[i];
      const std::string value = p.type == ParameterType::categorical ? sim::toml_string(p.text(point[i]))
                                : p.type == ParameterType::integer   ? fmt::format("{}", std::llround(point[i]))
                                                                     : toml_real(point[i]);
      line(fmt::format("{} = {}", p.name, value));
    }
  }
  for (const Parameter& p : c.declared) {
    out += "\n[[parameters]]\n";
    line(fmt::format("name = \"{}\"", p.name));
    line(fmt::format("type = \"{}\"", to_string(p.type)));
    if (p.type == ParameterType::categorical) {
      std::string list;
      for (const std::string& choice : p.choices) list += (list.empty() ? "" : ", ") + sim::toml_string(choice);
      line(fmt::format("choices = [{}]", list));
      if (p.default_value) line(fmt::format("default = {}", sim::toml_string(p.text(*p.default_value))));
    } else {
      line(fmt::format("range = [{}, {}]", toml_real(p.lo), toml_real(p.hi)), "value units");
      line(fmt::format("scale = \"{}\"", to_string(p.scale)),
           p.scale == Scale::log10 ? "gene = log10 value" : "gene = value");
      if (p.default_value) line(fmt::format("default = {}", toml_real(*p.default_value)));
    }
    line(fmt::format("sigma = {}", toml_real(p.sigma)), "in gene units");
  }
  return out;
}

namespace {

template <typename T>
void read(const toml::table& table, std::string_view prefix, std::string_view key, T& into, const std::string& source) {
  const toml::node* node = table.get(key);
  if (!node) return;
  // node->value<int>() of 1e11 or of 3.5 would be empty: say what was written and what is wanted.
  std::optional<T> value;
  if constexpr (std::is_same_v<T, int>) {
    if (const auto* i = node->as_integer()) {
      if (i->get() >= std::numeric_limits<int>::min() && i->get() <= std::numeric_limits<int>::max())
        value = static_cast<int>(i->get());
    }
  } else {
    value = node->value<T>();
  }
  if (!value) {
    std::ostringstream shown;
    node->visit([&shown](const auto& v) { shown << v; });
    const char* wanted = std::is_same_v<T, int> ? "a whole number (no decimal point or exponent), at most 2147483647"
                         : std::is_same_v<T, double>      ? "a number"
                         : std::is_same_v<T, std::string> ? "a string"
                                                          : "a value of another type";
    throw std::invalid_argument(
        fmt::format("{}: {}{} = {}: must be {}", source, prefix, key, sim::one_line(shown.str()), wanted));
  }
  into = *value;
}

void reject_unknown(const toml::table& table, std::string_view prefix, const std::set<std::string_view>& known,
                    const std::string& source) {
  for (const auto& [key, node] : table) {
    (void)node;
    if (!known.contains(key.str()))
      throw std::invalid_argument(fmt::format("{}: unknown key {}{}{}", source, prefix, key.str(),
                                              sim::did_you_mean(key.str(), {known.begin(), known.end()})));
  }
}

[[noreturn]] void reject_parameter(const std::string& source, const std::string& field, const toml::node& value,
                                   std::string_view allowed) {
  std::ostringstream shown;
  if (value.is_table()) shown << "(a table)";
  else if (const toml::array* array = value.as_array()) shown << *array;  // [1.0, 2.0, 3.0]
  else value.visit([&shown](const auto& v) { shown << v; });
  throw std::invalid_argument(fmt::format("{}: {} = {}: {}", source, field, sim::one_line(shown.str()), allowed));
}

std::optional<double> as_number(const toml::node& node) {
  if (const auto* f = node.as_floating_point()) return sim::toml_number(f->get());
  if (const auto* i = node.as_integer()) return static_cast<double>(i->get());
  return std::nullopt;
}

// One [[parameters]] entry. For the paper problem θ and ρ re-declare the paper's genes in `c` and
// any other name adds a scenario setting; for a program's problem every entry adds a parameter.
// `seen`: the names of the entries before this one (θ and ρ included), so none comes twice.
void read_parameter(const toml::node& node, std::size_t index, GaConfig& c, std::set<std::string>& seen,
                    const std::string& source) {
  const std::string at = fmt::format("parameters[{}]", index);
  const toml::table* t = node.as_table();
  if (!t)
    reject_parameter(source, at, node,
                     "must be a table ([[parameters]] with name, type, range or choices, scale, default, sigma)");
  static const std::set<std::string_view> known = {"name", "type", "range", "choices", "scale", "default", "sigma"};
  for (const auto& [key, value] : *t)
    if (!known.contains(key.str()))
      reject_parameter(source, at + "." + std::string(key.str()), value,
                       "unknown key" + sim::did_you_mean(key.str(), {known.begin(), known.end()}) +
                           " (allowed: name, type, range, choices, scale, default, sigma)");
  const toml::node* name_node = t->get("name");
  if (!name_node)
    throw std::invalid_argument(fmt::format("{}: {}.name is missing: every parameter needs a name", source, at));
  if (!name_node->is_string()) reject_parameter(source, at + ".name", *name_node, "must be a string");
  Parameter p;
  p.name = name_node->as_string()->get();
  const std::string field = fmt::format("{} ({})", at, p.name);
  const bool paper_gene = !c.program_names && (p.name == "theta" || p.name == "rho");
  if (c.program_names) {
    if (!is_program_name(p.name)) reject_parameter(source, at + ".name", *name_node, kProgramNameRule);
  } else if (!sim::is_setting_key(p.name)) {
    std::string allowed;
    for (std::string_view key : sim::setting_keys()) allowed += (allowed.empty() ? "" : ", ") + std::string(key);
    reject_parameter(source, at + ".name", *name_node, fmt::format("not a scenario setting (allowed: {})", allowed));
  }
  if (!seen.insert(p.name).second)
    reject_parameter(source, at + ".name", *name_node, "declared twice; names must be unique");
  if (const toml::node* n = t->get("type")) {
    const auto* text = n->as_string();
    if (!text || (text->get() != "real" && text->get() != "integer" && text->get() != "categorical"))
      reject_parameter(source, field + ".type", *n, "must be \"real\", \"integer\" or \"categorical\"");
    p.type = text->get() == "integer"       ? ParameterType::integer
             : text->get() == "categorical" ? ParameterType::categorical
                                            : ParameterType::real;
    if (p.type == ParameterType::categorical && !c.program_names)
      reject_parameter(source, field + ".type", *n,
                       "a scenario setting is a number: categorical parameters are a program's (--objective-command)");
  }
  if (p.type == ParameterType::categorical) {
    for (const char* key : {"range", "scale"})
      if (const toml::node* n = t->get(key))
        reject_parameter(source, field + "." + key, *n, "a categorical parameter has choices, not a range or a scale");
    const toml::node* choices = t->get("choices");
    if (!choices)
      throw std::invalid_argument(
          fmt::format("{}: {}.choices is missing: give a categorical its values, e.g. [\"a\", \"b\"]", source, field));
    const toml::array* list = choices->as_array();
    if (!list || list->empty() || list->size() > kMaxChoices)
      reject_parameter(source, field + ".choices", *choices,
                       fmt::format("must be an array of 1 to {} strings", kMaxChoices));
    for (std::size_t i = 0; i < list->size(); ++i) {
      const auto* text = list->get(i)->as_string();
      const std::string item = fmt::format("{}.choices[{}]", field, i);
      if (!text) reject_parameter(source, item, *list->get(i), "must be a string");
      const std::string& choice = text->get();
      if (!is_plain_choice(choice)) reject_parameter(source, item, *list->get(i), kChoiceRule);
      if (std::find(p.choices.begin(), p.choices.end(), choice) != p.choices.end())
        reject_parameter(source, item, *list->get(i), "each choice once");
      p.choices.push_back(choice);
    }
    p.lo = 0.0;
    p.hi = static_cast<double>(p.choices.size());
  } else {
    if (const toml::node* n = t->get("choices"))
      reject_parameter(source, field + ".choices", *n,
                       "only a categorical parameter has choices (type = \"categorical\")");
    if (const toml::node* n = t->get("scale")) {
      const auto* text = n->as_string();
      if (!text || (text->get() != "linear" && text->get() != "log" && text->get() != "log10"))
        reject_parameter(source, field + ".scale", *n, "must be \"linear\" or \"log\"");
      p.scale = text->get() == "linear" ? Scale::linear : Scale::log10;
    }
    if (!c.program_names && (sim::is_step_time_key(p.name) || sim::is_switch_key(p.name)) &&
        p.type == ParameterType::real)
      throw std::invalid_argument(fmt::format("{}: {}.type = \"real\"{}: {}", source, field,
                                              t->get("type") ? "" : " (the default)", real_step_time_refusal(p.name)));
    const toml::node* range = t->get("range");
    if (!range) throw std::invalid_argument(fmt::format("{}: {}.range is missing: give [lo, hi]", source, field));
    const toml::array* r = range->as_array();
    if (!r || r->size() != 2 || !as_number(*r->get(0)) || !as_number(*r->get(1)))
      reject_parameter(source, field + ".range", *range, "must be [lo, hi], two numbers");
    p.lo = *as_number(*r->get(0));
    p.hi = *as_number(*r->get(1));
    if (!std::isfinite(p.lo) || !std::isfinite(p.hi) || !(p.lo < p.hi))
      throw std::invalid_argument(
          fmt::format("{}: {}.range = [{}, {}]: must be two finite numbers with lo < hi", source, field, p.lo, p.hi));
    if (p.scale == Scale::log10 && !(p.lo > 0.0))
      throw std::invalid_argument(
          fmt::format("{}: {}.range = [{}, {}]: a log scale needs lo > 0 (the gene is "
                      "log10 of the value)",
                      source, field, p.lo, p.hi));
    // A range whose width overflows a double: σ and the GA's uniform draws would be infinite.
    if (!std::isfinite(p.gene_hi() - p.gene_lo()))
      throw std::invalid_argument(fmt::format(
          "{}: {}.range = [{}, {}]: hi - lo must be a finite number (below 1.8e308)", source, field, p.lo, p.hi));
    if (!c.program_names && sim::is_switch_key(p.name) && (p.lo < 0.0 || p.hi > 1.0 || p.scale != Scale::linear))
      throw std::invalid_argument(fmt::format("{}: {}.range = [{}, {}]: {} is a switch: a linear range within [0, 1]",
                                              source, field, p.lo, p.hi, p.name));
    if (p.type == ParameterType::integer && std::ceil(p.lo) > std::floor(p.hi))
      throw std::invalid_argument(
          fmt::format("{}: {}.range = [{}, {}]: an integer parameter's range must hold at least "
                      "one whole number (its values are rounded)",
                      source, field, p.lo, p.hi));
  }
  p.sigma = 0.1 * (p.gene_hi() - p.gene_lo());  // the paper's σ on θ: a tenth of the gene range
  if (const toml::node* n = t->get("sigma")) {
    const auto v = as_number(*n);
    if (!v || !std::isfinite(*v) || *v < 0.0)
      reject_parameter(source, field + ".sigma", *n, "must be a finite number >= 0 (gene units)");
    p.sigma = *v;
  }
  const toml::node* def = t->get("default");
  if (paper_gene) {
    if (def)
      reject_parameter(source, field + ".default", *def,
                       fmt::format("{} is always searched; its default is the paper's ({})", p.name,
                                   p.name == "theta" ? "1" : "600"));
    if (p.type != ParameterType::real)
      reject_parameter(source, field + ".type", *t->get("type"), fmt::format("{} is real", p.name));
    if (p.name == "theta") {
      if (p.scale != Scale::linear)
        reject_parameter(source, field + ".scale", *t->get("scale"), "theta's scale is linear");
      if (p.lo < 0.0 || p.hi > 1.0)
        throw std::invalid_argument(
            fmt::format("{}: {}.range = [{}, {}]: theta's range must lie in [0, 1]", source, field, p.lo, p.hi));
      c.bounds.theta_min = p.lo;
      c.bounds.theta_max = p.hi;
      c.sigma_theta = t->get("sigma") ? p.sigma : c.sigma_theta;
    } else {
      if (p.lo < 0.0)
        throw std::invalid_argument(
            fmt::format("{}: {}.range = [{}, {}]: rho must be >= 0", source, field, p.lo, p.hi));
      // The ρ gene's own limits (validate's ga.bounds), said in the range the user wrote.
      if (p.scale == Scale::log10 ? (p.gene_lo() < -300.0 || p.gene_hi() > 300.0) : p.hi > 1e300)
        throw std::invalid_argument(fmt::format("{}: {}.range = [{}, {}]: rho must lie in [{}, 1e300]", source, field,
                                                p.lo, p.hi, p.scale == Scale::log10 ? "1e-300" : "0"));
      c.rho_encoding = p.scale == Scale::log10 ? RhoEncoding::log10 : RhoEncoding::linear;
      c.bounds.rho_gene_min = p.gene_lo();
      c.bounds.rho_gene_max = p.gene_hi();
      c.sigma_rho_gene = t->get("sigma") ? p.sigma : c.sigma_rho_gene;
    }
    return;
  }
  if (def && p.type == ParameterType::categorical) {
    const auto* text = def->as_string();
    const auto it = text ? std::find(p.choices.begin(), p.choices.end(), text->get()) : p.choices.end();
    if (it == p.choices.end()) reject_parameter(source, field + ".default", *def, "must be one of the choices");
    p.default_value = static_cast<double>(it - p.choices.begin());
  } else if (def) {
    const auto v = as_number(*def);
    if (!v || !std::isfinite(*v) || *v < p.lo || *v > p.hi)
      reject_parameter(source, field + ".default", *def,
                       fmt::format("must be a number in the range [{}, {}]", p.lo, p.hi));
    p.default_value = *v;
  } else if (!c.program_names) {
    throw std::invalid_argument(
        fmt::format("{}: {}.default is missing: give the value the parameter keeps "
                    "when it is not searched (a landscape slice)",
                    source, field));
  }
  if (dimension(c) + 1 > kMaxParameters)
    throw std::invalid_argument(fmt::format("{}: {}: more than {} parameters{}", source, at, kMaxParameters,
                                            c.program_names ? "" : " (theta and rho included)"));
  c.declared.push_back(std::move(p));
}

}  // namespace

namespace {
void read_ga_table(const toml::table& ga, GaConfig& c, const std::string& source);
}  // namespace

std::vector<Assignment> split_assignments(std::string_view list) {
  std::vector<Assignment> out;
  std::string_view rest = list;
  while (!rest.empty()) {
    const std::size_t comma = rest.find(',');
    Assignment a;
    a.item = std::string(rest.substr(0, comma));
    rest = comma == std::string_view::npos ? std::string_view{} : rest.substr(comma + 1);
    const std::size_t eq = a.item.find('=');
    a.name = a.item.substr(0, eq);
    a.has_value = eq != std::string::npos;
    if (a.has_value) {
      const std::string text = a.item.substr(eq + 1);
      char* end = nullptr;
      const double v = text.empty() ? 0.0 : std::strtod(text.c_str(), &end);
      if (!text.empty() && end == text.c_str() + text.size() && std::isfinite(v)) a.value = v;
    }
    out.push_back(std::move(a));
  }
  return out;
}

void apply_sigmas(GaConfig& c, std::string_view list, std::string_view field) {
  const auto names = [&] {
    std::string all;
    for (const std::string& n : parameter_names(c)) all += (all.empty() ? "" : ", ") + n;
    return all;
  };
  std::vector<std::string> given;
  for (const Assignment& a : split_assignments(list)) {
    if (!a.value || *a.value < 0.0)
      throw std::invalid_argument(
          fmt::format("{} {}: must be NAME=SIGMA (SIGMA >= 0, gene units; names: {})", field, a.item, names()));
    // Two values for one gene: which was meant cannot be told.
    if (std::find(given.begin(), given.end(), a.name) != given.end())
      throw std::invalid_argument(
          fmt::format("{} {}: {} is given twice; one sigma per parameter", field, a.item, a.name));
    given.push_back(a.name);
    const double sigma = *a.value;
    if (is_paper_space(c) && a.name == "theta") {
      c.sigma_theta = sigma;
    } else if (is_paper_space(c) && a.name == "rho") {
      c.sigma_rho_gene = sigma;
    } else {
      bool found = false;
      for (Parameter& p : c.declared)
        if (p.name == a.name) {
          p.sigma = sigma;
          found = true;
        }
      if (!found)
        throw std::invalid_argument(
            fmt::format("{} {}: no parameter '{}' in the space (names: {})", field, a.item, a.name, names()));
    }
  }
}

toml::table parse_toml_table(std::string_view toml_text, const std::string& source) {
  try {
    return toml::parse(toml_text, source);
  } catch (const toml::parse_error& e) {
    throw std::invalid_argument(fmt::format("{}: {}", source, sim::one_line(e.description())));
  }
}

GaConfig parse_ga_config(std::string_view toml_text, const std::string& source, bool program_names) {
  return ga_config_from_table(parse_toml_table(toml_text, source), source, program_names);
}

GaConfig ga_config_from_table(const toml::table& root, const std::string& source, bool program_names) {
  GaConfig c;
  c.program_names = program_names;
  const toml::table* ga = root["ga"].as_table();
  if (ga) read_ga_table(*ga, c, source);
  if (const toml::node* params = root.get("parameters")) {
    const toml::array* list = params->as_array();
    if (!list)
      reject_parameter(source, "parameters", *params,
                       "must be an array of tables: one [[parameters]] entry per parameter");
    std::set<std::string> seen;
    for (std::size_t i = 0; i < list->size(); ++i) read_parameter(*list->get(i), i, c, seen, source);
  }
  // The points of generation 0, by the names of the space just declared.
  if (const toml::node* initial = ga ? ga->get("initial") : nullptr) {
    const toml::array* list = initial->as_array();
    if (!list || !list->is_array_of_tables())
      reject_parameter(source, "ga.initial", *initial,
                       "must be an array of tables: one [[ga.initial]] entry per point, NAME = value for each "
                       "parameter");
    for (std::size_t i = 0; i < list->size(); ++i) {
      const std::string where = fmt::format("{}: ga.initial[{}]", source, i);
      std::vector<NamedValue> given;
      for (const auto& [key, node] : *list->get(i)->as_table()) {
        NamedValue v;
        v.name = std::string(key.str());
        std::ostringstream shown;
        node.visit([&shown](const auto& x) { shown << x; });
        v.shown = sim::one_line(shown.str());
        if (node.is_integer() || node.is_floating_point()) v.number = node.value<double>();
        if (const auto* text = node.as_string()) v.choice = text->get();
        given.push_back(std::move(v));
      }
      c.initial.push_back(named_point(c, given, where));
    }
  }
  validate(c);  // its messages name the [ga] field (the parameters were checked above, naming `source`)
  return c;
}

namespace {

void read_ga_table(const toml::table& ga_table, GaConfig& c, const std::string& source) {
  const toml::table* ga = &ga_table;
  reject_unknown(*ga, "ga.",
                 {"population", "generations", "elite_fraction", "parent_fraction", "mutation_probability",
                  "reinit_probability", "sigma_theta", "sigma_rho_gene", "rho_encoding", "held_out_trials",
                  "reevaluate_top", "hall_of_fame", "direction", "bounds", "initial"},
                 source);
  read(*ga, "ga.", "population", c.population, source);
  read(*ga, "ga.", "generations", c.generations, source);
  read(*ga, "ga.", "elite_fraction", c.elite_fraction, source);
  read(*ga, "ga.", "parent_fraction", c.parent_fraction, source);
  read(*ga, "ga.", "mutation_probability", c.mutation_probability, source);
  read(*ga, "ga.", "reinit_probability", c.reinit_probability, source);
  read(*ga, "ga.", "sigma_theta", c.sigma_theta, source);
  read(*ga, "ga.", "sigma_rho_gene", c.sigma_rho_gene, source);
  std::string encoding(to_string(c.rho_encoding));
  read(*ga, "ga.", "rho_encoding", encoding, source);
  c.rho_encoding = parse_rho_encoding(encoding, "ga.rho_encoding");
  read(*ga, "ga.", "held_out_trials", c.held_out_trials, source);
  read(*ga, "ga.", "reevaluate_top", c.reevaluate_top, source);
  read(*ga, "ga.", "hall_of_fame", c.hall_of_fame, source);
  std::string direction(to_string(c.direction));
  read(*ga, "ga.", "direction", direction, source);
  c.direction = parse_direction(direction, source + ": ga.direction");
  if (const toml::table* b = (*ga)["bounds"].as_table()) {
    reject_unknown(*b, "ga.bounds.", {"theta_min", "theta_max", "rho_gene_min", "rho_gene_max"}, source);
    read(*b, "ga.bounds.", "theta_min", c.bounds.theta_min, source);
    read(*b, "ga.bounds.", "theta_max", c.bounds.theta_max, source);
    read(*b, "ga.bounds.", "rho_gene_min", c.bounds.rho_gene_min, source);
    read(*b, "ga.bounds.", "rho_gene_max", c.bounds.rho_gene_max, source);
  }
}

}  // namespace

}  // namespace swarmtune::ga
