// swarmtune report RUN_DIR [--out FILE] [--landscape CSV] [--replay HTML] [--axes NAME,NAME]
// One self-contained HTML page for an evolve, refine, compare or landscape folder, drawn by
// experiments/report.py (installed beside the plot scripts) with Debian's python3-plotly: the
// settings, the answer with its CI, fitness per generation, the population over the landscape,
// the held-out stage, a comparison's curves and tests. A program's run (--objective-command)
// speaks its space's names, its points drawn over --axes (default: its first two numeric
// parameters). The script checks the folder and names what is missing or damaged; this command
// runs it and passes on its exit status.

#include <sys/wait.h>
#include <unistd.h>

#include <cstdlib>
#include <filesystem>
#include <memory>
#include <stdexcept>
#include <string>
#include <vector>

#include <fmt/format.h>

#include "experiments/commands/commands.h"
#include "experiments/commands/common.h"
#include "experiments/commands/data_dir.h"

namespace swarmtune::cli {
namespace {

constexpr const char* kPython = "/usr/bin/python3";

struct ReportFlags {
  std::string run_dir, out, landscape, replay, axes;
};

void run_report(const ReportFlags& f) {
  if (!std::filesystem::exists(f.run_dir))
    throw std::invalid_argument(fmt::format("RUN_DIR = {}: no such folder or file", f.run_dir));
  if (::access(kPython, X_OK) != 0)
    throw std::runtime_error(fmt::format(
        "report needs {} with python3-plotly and python3-numpy (experiments/install-deps.sh installs them)", kPython));
  const std::string script = (data_dir() / "report.py").string();
  std::vector<std::string> args = {kPython, script, f.run_dir};
  for (const auto& [flag, value] :
       {std::pair{"--out", &f.out}, {"--landscape", &f.landscape}, {"--replay", &f.replay}, {"--axes", &f.axes}})
    if (!value->empty()) args.insert(args.end(), {flag, *value});
  std::vector<char*> argv;
  for (std::string& a : args) argv.push_back(a.data());
  argv.push_back(nullptr);
  // fork + exec rather than a shell, so no path needs quoting.
  const pid_t pid = ::fork();
  if (pid < 0) throw std::runtime_error("report: cannot start " + std::string(kPython));
  if (pid == 0) {
    // The script's one-line refusal in the binary's own form ("swarmtune: error: report: ...").
    ::setenv("SWARMTUNE_REPORT_PREFIX", "swarmtune: error: report", 1);
    ::execv(kPython, argv.data());
    ::_exit(127);
  }
  int status = 0;
  while (::waitpid(pid, &status, 0) < 0)
    if (errno != EINTR) throw std::runtime_error("report: lost the report script");
  const int code = WIFEXITED(status) ? WEXITSTATUS(status) : 128 + WTERMSIG(status);
  if (code == 127) throw std::runtime_error(fmt::format("report: could not run {} {}", kPython, script));
  // The script said what went wrong, in one line naming the file: pass its status on, add nothing.
  if (code != 0) throw CLI::RuntimeError(code);
}

}  // namespace

void add_report(CLI::App& app) {
  auto f = std::make_shared<ReportFlags>();
  CLI::App* cmd = app.add_subcommand(
      "report", "one self-contained HTML page for an evolve, refine, compare or landscape folder (plotly, offline)");
  cmd->add_option("run_dir", f->run_dir, "the run folder (or a landscape CSV)")->required();
  cmd->add_option("--out", f->out, "the HTML page (default RUN_DIR/report.html)");
  cmd->add_option("--landscape", f->landscape, "a landscape CSV drawn behind the (θ, log10 ρ) charts");
  cmd->add_option("--replay", f->replay, "the answer's replay page to link (default RUN_DIR/replay.html if present)");
  cmd->add_option("--axes", f->axes,
                  "a program's run: the two parameters (NAME,NAME) its points are drawn over, or one NAME (fitness "
                  "against it); default the space's first two numeric ones");
  cmd->callback([f] { run_report(*f); });
}

}  // namespace swarmtune::cli
