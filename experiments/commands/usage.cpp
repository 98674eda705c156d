#include "experiments/commands/usage.h"

#include <algorithm>
#include <stdexcept>

#include <fmt/format.h>

namespace swarmtune::cli {
namespace {

CLI::App* find_subcommand(CLI::App& app, const std::string& name) {
  for (CLI::App* sub : app.get_subcommands([](CLI::App*) { return true; }))
    if (sub->check_name(name)) return sub;
  return nullptr;
}

std::vector<std::string> subcommand_names(CLI::App& app) {
  std::vector<std::string> names;
  for (const CLI::App* sub : app.get_subcommands([](CLI::App*) { return true; })) names.push_back(sub->get_name());
  return names;
}

// Every long and short name of the options of `chain` (a command and the commands above it).
std::vector<std::string> option_names(const std::vector<CLI::App*>& chain) {
  std::vector<std::string> names;
  for (const CLI::App* app : chain)
    for (const CLI::Option* opt : app->get_options()) {
      for (const std::string& n : opt->get_lnames()) names.push_back("--" + n);
      for (const std::string& n : opt->get_snames()) names.push_back("-" + n);
    }
  return names;
}

std::string join(const std::vector<std::string>& words) {
  std::string out;
  for (const std::string& w : words) out += (out.empty() ? "" : ", ") + w;
  return out;
}

std::string suggestion(std::string_view word, const std::vector<std::string>& candidates) {
  const std::string near = nearest(word, candidates);
  return near.empty() ? std::string() : fmt::format(" (did you mean {}?)", near);
}

bool takes_value(const std::vector<CLI::App*>& chain, const std::string& name) {
  for (CLI::App* app : chain)
    if (const CLI::Option* opt = app->get_option_no_throw(name)) return opt->get_type_size_max() > 0;
  return false;
}

}  // namespace

std::optional<std::string> unknown_word(CLI::App& app, const std::vector<std::string>& args) {
  std::vector<CLI::App*> chain{&app};
  bool positional_seen = false;  // a positional argument of the current command (e.g. a file)
  for (std::size_t i = 0; i < args.size(); ++i) {
    const std::string& word = args[i];
    if (word == "--") break;
    CLI::App* here = chain.back();
    // A negative number ("-5", "-0.5") is a value, not an option: CLI11 judges it in place.
    const bool negative_number = word.size() > 1 && word[0] == '-' &&
                                 word.find_first_not_of("0123456789.eE+-", 1) == std::string::npos &&
                                 (word[1] >= '0' && word[1] <= '9');
    if (word.size() > 1 && word[0] == '-' && !negative_number) {
      const std::string name = word.substr(0, word.find('='));
      bool known = false;
      for (CLI::App* a : chain) known = known || a->get_option_no_throw(name) != nullptr;
      if (!known && name.rfind("--", 0) != 0 && name.size() > 2) known = true;  // -abc: let CLI11 judge
      if (!known) {
        const std::string where = chain.size() > 1 ? here->get_name() + ": " : "";
        return fmt::format("{}unknown option {}{}", where, name, suggestion(name, option_names(chain)));
      }
      if (word.find('=') == std::string::npos && takes_value(chain, name)) ++i;  // skip its value
      continue;
    }
    if (CLI::App* sub = find_subcommand(*here, word)) {
      chain.push_back(sub);
      positional_seen = false;
      continue;
    }
    const std::vector<std::string> subs = subcommand_names(*here);
    const bool wants_command = !subs.empty() && here->get_require_subcommand_min() > 0;
    if (wants_command && !positional_seen) {
      const std::string where = chain.size() > 1 ? here->get_name() + " " : "";
      return fmt::format("unknown {}command '{}'{}; commands: {}", where, word, suggestion(word, subs), join(subs));
    }
    positional_seen = true;
  }
  return std::nullopt;
}

std::string help_text(CLI::App& app, const std::vector<std::string>& names) {
  CLI::App* here = &app;
  for (const std::string& name : names) {
    CLI::App* sub = find_subcommand(*here, name);
    if (!sub) {
      const std::vector<std::string> subs = subcommand_names(*here);
      if (subs.empty())  // a command without subcommands: its flags are what help can show
        throw std::invalid_argument(fmt::format("help: {} has no subcommand '{}'; its flags: swarmtune help {}",
                                                here->get_name(), name, here->get_name()));
      throw std::invalid_argument(
          fmt::format("help: unknown command '{}'{}; commands: {}", name, suggestion(name, subs), join(subs)));
    }
    here = sub;
  }
  return here->help();
}

}  // namespace swarmtune::cli
