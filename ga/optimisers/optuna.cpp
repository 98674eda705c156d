// Optuna's samplers (Python, Debian's python3-optuna) behind the optimiser interface
// (ga/optimiser.h), as "optuna-tpe" (TPESampler) and "optuna-cmaes" (CmaEsSampler).
//
// How it runs: a temporary folder gets driver.py, which `PYTHON driver.py SAMPLER SEED DIMS
// [X0 ...]` runs (posix_spawnp, no shell; ga/optimisers/driver.h). The driver asks Optuna for one
// point at a time (study.ask over the unit box of every gene, then study.tell), sends it on fd 3 as
//     A U1 U2 ... UDIMS                 (%.17g, each in [0, 1])
// and reads the point's training fitness back from stdin, one line; "STOP" ends it (the budget is
// spent), and it exits 0. The unit box maps linearly onto the gene box (θ, log10 ρ, then each
// declared parameter's gene), so CMA-ES's one step size means the same share of every range, as
// in experiments/optuna/compare.py; TPE is unaffected.
//
// Budget: the Ledger's, one evaluation at a time at the declared cost: a point that would take
// the run past the budget is answered STOP and not evaluated. Rounds: --noise crn (default)
// evaluates every point on round_base, fresh the k-th on round_base + k. CMA-ES starts at the
// request's start point (where the local NLopt algorithms start) or the box's centre.
//
// Determinism: Optuna's sampler seed is derived from the request's seed, points are asked and
// told one by one (no parallel trials), and the objective is deterministic, so the same request
// gives the same log. An invalid evaluation is told as fitness 0 (the worst), as irace is.

#include <sys/wait.h>

#include <cmath>
#include <cstdint>
#include <stdexcept>
#include <string>
#include <string_view>
#include <vector>

#include <fmt/format.h>

#include "ga/optimisers/driver.h"
#include "ga/optimisers/family.h"
#include "ga/space.h"
#include "sim/rng.h"

namespace swarmtune::ga {
namespace {

constexpr std::string_view kWho = "optuna: driver.py";

constexpr std::string_view kDriver =
    R"PY(# swarmtune's Optuna driver (ga/optimisers/optuna.cpp wrote it; it runs in a temporary folder).
# Arguments: SAMPLER SEED DIMS [X0_1 ... X0_DIMS]. Points go to swarmtune on fd 3 as "A U1 U2 ...",
# their fitness comes back on stdin, "STOP" when the budget is spent.
import os
import sys
import warnings

sampler_name, seed, dims = sys.argv[1], int(sys.argv[2]), int(sys.argv[3])
x0 = [float(v) for v in sys.argv[4:4 + dims]]
try:
    import optuna
except ImportError as e:
    print(f"cannot import optuna ({e}) in {sys.executable}", file=sys.stderr)
    sys.exit(3)
optuna.logging.set_verbosity(optuna.logging.WARNING)
warnings.filterwarnings("ignore")
names = [f"g{k}" for k in range(dims)]
if sampler_name == "tpe":
    sampler = optuna.samplers.TPESampler(seed=seed)
else:
    sampler = optuna.samplers.CmaEsSampler(seed=seed, x0=dict(zip(names, x0)))
study = optuna.create_study(direction="maximize", sampler=sampler)
space = {n: optuna.distributions.FloatDistribution(0.0, 1.0) for n in names}
to_parent = os.fdopen(3, "w")
while True:
    trial = study.ask(space)
    to_parent.write("A " + " ".join("%.17g" % trial.params[n] for n in names) + "\n")
    to_parent.flush()
    line = sys.stdin.readline().strip()
    if line in ("", "STOP"):
        break
    study.tell(trial, float(line))
)PY";

void optuna_phase(std::string_view sampler, const std::string& name, const OptimiserOptions& options, Ledger& ledger,
                  OptimiserRun& run, const OptimiseRequest& request) {
  const GaConfig& space = options.ga;
  // Every gene's range (θ, the ρ gene, then the declared ones), in the order of the driver's unit box.
  const std::vector<Parameter> box = parameters(space);
  const std::size_t dims = box.size();
  // Where CMA-ES starts, in the unit box.
  const std::vector<double> start = (request.start ? clip(*request.start, space) : box_centre(space)).genes;
  std::vector<std::string> argv = {options.python, "", std::string(sampler)};
  // Optuna's seeds are 32-bit.
  const std::uint64_t derived = sim::derive_seed(request.seed, {sim::stream_id(sim::Stream::optimiser), 11});
  argv.push_back(fmt::format("{}", derived % 4'294'967'296ULL));
  argv.push_back(fmt::format("{}", dims));
  for (std::size_t d = 0; d < dims; ++d)
    argv.push_back(fmt::format("{:.17g}", (start[d] - box[d].gene_lo()) / (box[d].gene_hi() - box[d].gene_lo())));

  driver::TempDir dir("optuna");
  driver::write_text("optuna", dir.path() / "driver.py", kDriver);
  argv[1] = (dir.path() / "driver.py").string();
  const auto log_path = dir.path() / "optuna.log";
  driver::Spawned child =
      driver::spawn("optuna", argv, log_path, "Optuna needs Python 3 with Debian's python3-optuna; --python names it");
  driver::LineReader reader(child.from_child.get());
  std::string line;
  std::uint64_t calls = 0;
  bool stopped = false;
  while (reader.next(line)) {
    const std::vector<std::string_view> w = driver::words(line);
    if (w.size() != 1 + dims || w[0] != "A")
      throw std::runtime_error(fmt::format("{} sent an unreadable line '{}'", kWho, line));
    std::vector<double> point(dims);
    for (std::size_t d = 0; d < dims; ++d) {
      const double u = driver::to_double(w[1 + d], line, kWho);
      if (!(u >= 0.0 && u <= 1.0))
        throw std::runtime_error(fmt::format("{} sent a point outside [0, 1]: '{}'", kWho, line));
      point[d] = box[d].gene_lo() + u * (box[d].gene_hi() - box[d].gene_lo());
    }
    const fitness::Candidate candidate = decode(clip(from_genes(point), space), space);
    const std::uint64_t round = options.rounds == RoundPolicy::fixed ? request.round_base : request.round_base + calls;
    std::string reply = "STOP\n";
    if (ledger.affordable() > 0) {
      try {
        const std::vector<fitness::Evaluation> e = ledger.evaluate({&candidate, 1}, round, name);
        ++calls;
        reply = fmt::format("{:.17g}\n", e.front().valid ? e.front().overall.fitness : 0.0);
      } catch (const BudgetExhausted&) {
      }
    }
    driver::send_all("optuna", child.to_child.get(), reply);
    if (reply == "STOP\n") {
      stopped = true;
      break;
    }
  }
  child.to_child.reset();
  const int status = child.child.wait();
  if (!stopped || !WIFEXITED(status) || WEXITSTATUS(status) != 0) {
    std::string why = driver::tail(log_path, 4);
    if (why.find("cannot import optuna") != std::string::npos) why += " (install Debian's python3-optuna)";
    throw std::runtime_error(fmt::format("optuna: '{}' {}{}: {}", child.command, driver::how_it_ended(status),
                                         stopped ? "" : " before the budget was spent", why));
  }
  run.stops.push_back(fmt::format("{}: budget spent after {} evaluations", name, calls));
}

std::vector<std::string> optuna_names() { return {"optuna-tpe", "optuna-cmaes"}; }

Optimiser make_optuna(std::string_view name, const OptimiserOptions& options) {
  const std::string_view sampler = name == "optuna-tpe" ? "tpe" : "cmaes";
  return ledgered(
      std::string(name), options.ga,
      [options, sampler, label = std::string(name)](Ledger& ledger, OptimiserRun& run, const OptimiseRequest& request) {
        optuna_phase(sampler, label, options, ledger, run, request);
      });
}

}  // namespace

OptimiserFamily optuna_family() { return {"Optuna", optuna_names, make_optuna}; }

}  // namespace swarmtune::ga
