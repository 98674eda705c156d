// swarmtune parameters: the reference tables of the scenario's settings, generated from their
// declarations (sim/settings.h), for docs/parameters.md; --check is what CI runs.

#include <memory>
#include <stdexcept>
#include <string>

#include <fmt/format.h>

#include "experiments/commands/commands.h"
#include "sim/io.h"
#include "sim/settings.h"

namespace swarmtune::cli {
namespace {

struct ParametersArgs {
  bool markdown = false;  // --markdown: print the tables
  std::string check;      // --check FILE: fail unless FILE's generated part is current
  std::string update;     // --update FILE: rewrite FILE's generated part
};

void run_parameters(const ParametersArgs& a) {
  if (!a.markdown && a.check.empty() && a.update.empty())
    throw std::invalid_argument("parameters: give --markdown, --check FILE or --update FILE");
  const std::string block = sim::settings_markdown();
  if (a.markdown) fmt::print("{}", block);
  for (const std::string* path : {&a.check, &a.update}) {
    if (path->empty()) continue;
    const std::string flag = path == &a.check ? "--check" : "--update";
    std::string text;
    try {
      text = sim::read_file(*path);
    } catch (const std::exception& e) {
      throw std::invalid_argument(fmt::format("{} {}: cannot be read: {}", flag, *path, e.what()));
    }
    const std::string current = sim::with_generated_block(text, block, flag + " " + *path);
    if (current == text) continue;
    if (path == &a.check)
      throw std::invalid_argument(
          fmt::format("--check {}: the generated scenario settings differ from the declarations (sim/settings.cpp); "
                      "run swarmtune parameters --update {}",
                      *path, *path));
    sim::write_file_atomic(*path, current);
    fmt::print("wrote {}\n", *path);
  }
}

}  // namespace

void add_parameters(CLI::App& app) {
  auto args = std::make_shared<ParametersArgs>();
  CLI::App* cmd = app.add_subcommand(
      "parameters", "the scenario settings' reference tables, generated from their declarations (docs/parameters.md)");
  cmd->add_flag("--markdown", args->markdown, "print the tables as Markdown");
  cmd->add_option("--check", args->check, "fail (exit 2) unless this file's generated part is what --markdown prints");
  cmd->add_option("--update", args->update, "rewrite this file's generated part");
  cmd->callback([args] { run_parameters(*args); });
}

}  // namespace swarmtune::cli
