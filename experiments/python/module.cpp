// The Python module `swarmtune` (pybind11): the evaluator and the simulator for Python drivers
// (experiments/optuna/) and notebooks, with the command line's numbers.
//
//   evaluate(params, *, trials, seed, threads, protocol, protocol_toml, engine, round, stream)
//       -> dict, the object `swarmtune evaluate --json` prints (evaluate_json: its text)
//   simulate(params=None, *, scenario, seed, robots, duration)
//       -> numpy float64 array, one row per sample: t, outside, r0, r1, ... (trace.csv's columns)
//
// Every argument is checked here, at the edge, and a bad one raises ValueError (TypeError for a
// wrong type, FileNotFoundError for a missing file) whose message names the argument, its value
// and what is allowed. The GIL is released while simulations run, so Python threads can drive
// several evaluations at once.

#include <pybind11/numpy.h>
#include <pybind11/pybind11.h>
#include <pybind11/stl.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdint>
#include <filesystem>
#include <limits>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include <fmt/format.h>
#include <fmt/ranges.h>

#include "experiments/commands/common.h"
#include "fitness/evaluator.h"
#include "fitness/protocol.h"
#include "ga/config.h"
#include "ga/repeat_seeds.h"
#include "ga/space.h"
#include "ga/statistics.h"
#include "sim/readings.h"
#include "sim/scenario.h"
#include "sim/world.h"

namespace py = pybind11;

namespace swarmtune::python {
namespace {

constexpr int kMaxTrials = 1'000'000;
constexpr int kMaxThreads = 4096;

[[noreturn]] void raise(PyObject* type, const std::string& message) {
  PyErr_SetString(type, message.c_str());
  throw py::error_already_set();
}

std::string text_of(const py::handle& value) { return py::repr(value).cast<std::string>(); }

// Whether `value` is a whole number: a Python int or anything that says it is one through
// __index__ (numpy's integer types), never a bool, a float or a float-like.
bool is_whole(const py::handle& value) {
  return !py::isinstance<py::bool_>(value) && (py::isinstance<py::int_>(value) || PyIndex_Check(value.ptr()));
}
// The int of such a value (numpy.int64(7) → 7).
py::int_ as_int(const py::handle& value) { return py::reinterpret_steal<py::int_>(PyNumber_Index(value.ptr())); }

// A whole number (is_whole) in [lo, hi].
long long whole(const py::handle& value, std::string_view field, long long lo, long long hi,
                std::string_view what = {}) {
  if (!is_whole(value))
    raise(PyExc_TypeError, fmt::format("{} = {}: must be a whole number (int) in [{}, {}]{}", field, text_of(value), lo,
                                       hi, what.empty() ? "" : fmt::format(" ({})", what)));
  const py::int_ number = as_int(value);
  const bool in_range = number >= py::int_(lo) && number <= py::int_(hi);
  if (!in_range)
    raise(PyExc_ValueError, fmt::format("{} = {}: must be in [{}, {}]{}", field, text_of(value), lo, hi,
                                        what.empty() ? "" : fmt::format(" ({})", what)));
  return number.cast<long long>();
}

// A seed: a Python int in [0, 2^64 − 1], as the CLI's --seed.
std::uint64_t seed_of(const py::handle& value, std::string_view field = "seed") {
  const auto limit = std::numeric_limits<std::uint64_t>::max();
  if (!is_whole(value) || as_int(value) < py::int_(0) || as_int(value) > py::int_(limit))
    raise(PyExc_ValueError, fmt::format("{} = {}: must be a whole number in [0, {}]", field, text_of(value), limit));
  return as_int(value).cast<std::uint64_t>();
}

// A real number (a float, numpy's floats among them, or a whole number; not bool), finite.
double real(const py::handle& value, std::string_view field) {
  if (!(py::isinstance<py::float_>(value) || is_whole(value)))
    raise(PyExc_TypeError, fmt::format("{} = {}: must be a number", field, text_of(value)));
  const double x = py::isinstance<py::float_>(value) ? value.cast<double>() : as_int(value).cast<double>();
  if (!std::isfinite(x)) raise(PyExc_ValueError, fmt::format("{} = {}: must be finite", field, text_of(value)));
  return x;
}

const std::string kParamsHelp = fmt::format(
    "the parameters are theta in [0, 1] and rho >= 0 (or log10_rho, the gene: rho = 10^log10_rho), and "
    "optionally any other scenario setting of an N-dimensional space ({})",
    ga::extra_setting_keys());

struct Params {
  std::optional<double> theta, rho;
  std::vector<fitness::Setting> extra;  // further scenario settings (sim::setting_keys()), as given
};

// {"theta": .., "rho": ..} or {"theta": .., "log10_rho": ..}; every key known, none twice.
Params params_of(const py::handle& params) {
  Params p;
  if (params.is_none()) return p;
  if (!py::isinstance<py::dict>(params))
    raise(PyExc_TypeError, fmt::format("params = {}: must be a dict such as {{'theta': 1.0, 'rho': 600.0}}; {}",
                                       text_of(params), kParamsHelp));
  for (const auto& [key, value] : py::reinterpret_borrow<py::dict>(params)) {
    const std::string name = py::isinstance<py::str>(key) ? key.cast<std::string>() : text_of(key);
    const std::string field = fmt::format("params['{}']", name);
    if (name == "theta") {
      const double x = real(value, field);
      if (x < 0.0 || x > 1.0)
        raise(PyExc_ValueError, fmt::format("{} = {}: must be in [0, 1] (θ, the leave probability "
                                            "of a robot alone)",
                                            field, text_of(value)));
      p.theta = x;
    } else if (name == "rho" || name == "log10_rho") {
      if (p.rho) raise(PyExc_ValueError, "params: give rho or log10_rho, not both");
      const double x = real(value, field);
      if (name == "rho" && x < 0.0)
        raise(PyExc_ValueError, fmt::format("{} = {}: must be >= 0 (ρ, the weight of the density "
                                            "estimate)",
                                            field, text_of(value)));
      p.rho = name == "rho" ? x : std::pow(10.0, x);
      if (!std::isfinite(*p.rho))
        raise(PyExc_ValueError, fmt::format("{} = {}: 10^{} is not finite", field, text_of(value), x));
    } else if (sim::is_setting_key(name)) {
      p.extra.push_back({name, real(value, field)});  // the scenario's own checks follow
    } else {
      raise(PyExc_ValueError, fmt::format("params: unknown key {}; {}", text_of(key), kParamsHelp));
    }
  }
  return p;
}

fitness::Candidate candidate_of(const py::handle& params) {
  const Params p = params_of(params);
  if (!p.theta) raise(PyExc_ValueError, fmt::format("params: 'theta' is missing; {}", kParamsHelp));
  if (!p.rho) raise(PyExc_ValueError, fmt::format("params: 'rho' (or 'log10_rho') is missing; {}", kParamsHelp));
  return {*p.theta, *p.rho, p.extra};
}

std::string path_of(const py::handle& value, std::string_view field) {
  if (!py::isinstance<py::str>(value) && !py::hasattr(value, "__fspath__"))
    raise(PyExc_TypeError, fmt::format("{} = {}: must be a path (str or os.PathLike) or None", field, text_of(value)));
  const std::string path = py::str(py::module_::import("os").attr("fspath")(value)).cast<std::string>();
  // Python's own classes: a directory is IsADirectoryError, anything else not a file (a FIFO, a
  // device) a ValueError saying what it is, a missing path FileNotFoundError.
  std::error_code ec;
  const std::filesystem::file_status st = std::filesystem::status(path, ec);
  if (st.type() == std::filesystem::file_type::not_found || (ec && !std::filesystem::exists(st)))
    raise(PyExc_FileNotFoundError, fmt::format("{} = '{}': no such file", field, path));
  if (st.type() == std::filesystem::file_type::directory)
    raise(PyExc_IsADirectoryError, fmt::format("{} = '{}': is a directory; it must name a file", field, path));
  if (st.type() != std::filesystem::file_type::regular)
    raise(PyExc_ValueError, fmt::format("{} = '{}': not a regular file (a FIFO, a device or a socket); it must name a "
                                        "file",
                                        field, path));
  return path;
}

// The protocol: a file, TOML text or the paper's (built in); `trials` per variant if given.
fitness::Protocol protocol_of(const py::handle& path, const py::handle& toml, const py::handle& trials) {
  if (!path.is_none() && !toml.is_none())
    raise(PyExc_ValueError, "protocol and protocol_toml: give one of them (or neither: the paper's)");
  fitness::Protocol protocol;
  if (!toml.is_none()) {
    if (!py::isinstance<py::str>(toml))
      raise(PyExc_TypeError, fmt::format("protocol_toml = {}: must be TOML text (str)", text_of(toml)));
    protocol = fitness::parse_protocol(toml.cast<std::string>(), "protocol_toml");
  } else if (!path.is_none()) {
    protocol = fitness::load_protocol(path_of(path, "protocol"));
  } else {
    protocol = fitness::paper_protocol();
  }
  if (!trials.is_none())
    fitness::override_trials(protocol, static_cast<int>(whole(trials, "trials", 1, kMaxTrials, "per variant")));
  fitness::validate(protocol);
  return protocol;
}

sim::Stream stream_of(const std::string& name) {
  if (name == "trial") return sim::Stream::trial;
  if (name == "held_out") return sim::Stream::held_out;
  raise(PyExc_ValueError, fmt::format("stream = '{}': must be 'trial' (training trials) or 'held_out' "
                                      "(the held-out re-evaluation's)",
                                      name));
}

// What `swarmtune evaluate --json` computes for these arguments (experiments/commands/evaluate.cpp).
nlohmann::json evaluate_report(const py::handle& params, const py::handle& trials, const py::handle& seed,
                               const py::handle& threads, const py::handle& protocol_path,
                               const py::handle& protocol_toml, const std::string& engine, const py::handle& round,
                               const std::string& stream) {
  const fitness::Candidate candidate = candidate_of(params);
  const fitness::Protocol protocol = protocol_of(protocol_path, protocol_toml, trials);
  fitness::EvaluatorOptions options;
  options.seed = seed_of(seed);
  options.threads = static_cast<int>(whole(threads, "threads", 0, kMaxThreads, "0 = all hardware threads"));
  options.engine = engine;
  const auto r = seed_of(round, "round");
  const sim::Stream purpose = stream_of(stream);
  const std::vector<std::string> engines = cli::engine_names();
  if (std::find(engines.begin(), engines.end(), engine) == engines.end())
    raise(PyExc_ValueError,
          fmt::format("engine = '{}': unknown engine; valid engines: {}", engine, fmt::join(engines, ", ")));
  fitness::Evaluator evaluator(cli::make_engine(engine), protocol, options);
  const auto started = std::chrono::steady_clock::now();
  fitness::Evaluation e;
  {
    py::gil_scoped_release release;
    e = evaluator.evaluate_one(candidate, r, purpose);
  }
  const double wall = std::chrono::duration<double>(std::chrono::steady_clock::now() - started).count();
  return cli::evaluate_report(e, protocol, options, wall);
}

py::array_t<double> simulate(const py::handle& params, const py::handle& scenario_path, const py::handle& seed,
                             const py::handle& robots, const py::handle& duration) {
  const Params p = params_of(params);
  sim::Scenario scenario =
      scenario_path.is_none() ? sim::figure4a_scenario() : sim::load_scenario(path_of(scenario_path, "scenario"));
  // The built-in scenario on the default readings, as `swarmtune simulate` runs it; a file, its own.
  if (scenario_path.is_none()) sim::apply_readings(scenario, sim::kDefaultReadings);
  if (p.theta) scenario.controller.theta = *p.theta;
  if (p.rho) scenario.controller.rho = *p.rho;
  for (const fitness::Setting& setting : p.extra) sim::apply_setting(scenario, setting.key, setting.value);
  if (!robots.is_none()) scenario.robots = static_cast<int>(whole(robots, "robots", 1, 100000));
  if (!duration.is_none()) {
    const double d = real(duration, "duration");
    if (d < 1e-3 || d > 1e9)
      raise(PyExc_ValueError, fmt::format("duration = {}: must be in [0.001, 1e9] (s)", text_of(duration)));
    scenario.duration = d;
  }
  sim::validate(scenario);
  const std::uint64_t s = seed_of(seed);
  sim::OccupancyTrace trace;
  {
    py::gil_scoped_release release;
    trace = sim::simulate(scenario, s);
  }
  const std::size_t rows = trace.samples(), counts = trace.columns();
  py::array_t<double> out({rows, counts + 1});
  auto view = out.mutable_unchecked<2>();
  for (std::size_t i = 0; i < rows; ++i) {
    view(static_cast<py::ssize_t>(i), 0) = trace.times[i];
    for (std::size_t c = 0; c < counts; ++c)
      view(static_cast<py::ssize_t>(i), static_cast<py::ssize_t>(c + 1)) = trace.counts[i * counts + c];
  }
  return out;
}

// A sequence of numbers for the statistics helpers: ∞ allowed (compare's "never reached"), NaN
// not (it has no place in an order, so no quantile, rank or sign).
std::vector<double> reals(const py::handle& values, std::string_view field) {
  std::vector<double> out;
  for (const py::handle& v : py::iter(values)) {
    if (!(py::isinstance<py::float_>(v) || is_whole(v)))
      raise(PyExc_TypeError, fmt::format("{}: {} is not a number", field, text_of(v)));
    out.push_back(py::isinstance<py::float_>(v) ? v.cast<double>() : as_int(v).cast<double>());
    if (std::isnan(out.back()))
      raise(PyExc_ValueError, fmt::format("{}[{}] = nan: must be a number (inf allowed)", field, out.size() - 1));
  }
  return out;
}

// quantile's q: a fraction, never clamped.
double fraction(double q) {
  if (!(q >= 0.0 && q <= 1.0)) raise(PyExc_ValueError, fmt::format("q = {}: must be in [0, 1]", q));
  return q;
}

// wilcoxon's pairs: as many in a as in b, and every difference a sign (inf − inf has none).
void check_pairs(const std::vector<double>& a, const std::vector<double>& b) {
  if (a.size() != b.size())
    raise(PyExc_ValueError, fmt::format("a has {} values and b {}: the test pairs them, one each", a.size(), b.size()));
  for (std::size_t i = 0; i < a.size(); ++i)
    if (std::isnan(a[i] - b[i]))
      raise(PyExc_ValueError, fmt::format("a[{0}] − b[{0}] = {1} − {2}: the difference has no sign", i, a[i], b[i]));
}

// holm's p-values: probabilities.
std::vector<double> probabilities(const py::handle& values) {
  std::vector<double> p = reals(values, "p");
  for (std::size_t i = 0; i < p.size(); ++i)
    if (!(p[i] >= 0.0 && p[i] <= 1.0)) raise(PyExc_ValueError, fmt::format("p[{}] = {}: must be in [0, 1]", i, p[i]));
  return p;
}

// start_point's box: finite bounds, lo < hi on every axis.
const std::vector<std::pair<double, double>>& checked_box(const std::vector<std::pair<double, double>>& box) {
  if (box.empty()) raise(PyExc_ValueError, "box = []: needs one (lo, hi) per parameter");
  for (std::size_t i = 0; i < box.size(); ++i)
    if (!std::isfinite(box[i].first) || !std::isfinite(box[i].second) || !(box[i].first < box[i].second))
      raise(PyExc_ValueError,
            fmt::format("box[{}] = ({}, {}): must be finite with lo < hi", i, box[i].first, box[i].second));
  return box;
}

}  // namespace
}  // namespace swarmtune::python

PYBIND11_MODULE(swarmtune, m) {
  namespace st = swarmtune;
  namespace sp = swarmtune::python;
  m.doc() =
      "swarmtune: the e-puck resource-discrimination simulator and the paper's fitness "
      "(Campo et al., PLoS ONE 2011), with the command line's numbers";
  m.attr("__version__") = SWARMTUNE_VERSION;  // the project's version, as swarmtune --version

  const auto json_loads = [](const nlohmann::json& j) { return py::module_::import("json").attr("loads")(j.dump()); };
  m.def(
      "evaluate",
      [json_loads](py::handle params, py::handle trials, py::handle seed, py::handle threads, py::handle protocol,
                   py::handle protocol_toml, std::string engine, py::handle round, std::string stream) {
        return json_loads(
            sp::evaluate_report(params, trials, seed, threads, protocol, protocol_toml, engine, round, stream));
      },
      py::arg("params"), py::kw_only(), py::arg("trials") = py::none(), py::arg("seed") = 1, py::arg("threads") = 0,
      py::arg("protocol") = py::none(), py::arg("protocol_toml") = py::none(), py::arg("engine") = "robot",
      py::arg("round") = 0, py::arg("stream") = "trial",
      "The paper's fitness of one genotype, params = {'theta': T, 'rho': R} (or 'log10_rho'), on a "
      "protocol (None: the paper's; a file; or protocol_toml text), `trials` per variant. Returns the "
      "dict that `swarmtune evaluate --json` prints for the same arguments. round and stream "
      "('trial' | 'held_out') pick the trials, as the optimisers do.");
  m.def(
      "evaluate_json",
      [](py::handle params, py::handle trials, py::handle seed, py::handle threads, py::handle protocol,
         py::handle protocol_toml, std::string engine, py::handle round, std::string stream) {
        return sp::evaluate_report(params, trials, seed, threads, protocol, protocol_toml, engine, round, stream)
            .dump();
      },
      py::arg("params"), py::kw_only(), py::arg("trials") = py::none(), py::arg("seed") = 1, py::arg("threads") = 0,
      py::arg("protocol") = py::none(), py::arg("protocol_toml") = py::none(), py::arg("engine") = "robot",
      py::arg("round") = 0, py::arg("stream") = "trial",
      "evaluate(), as the exact JSON text `swarmtune evaluate --json` prints (without its newline).");
  m.def("simulate", &sp::simulate, py::arg("params") = py::none(), py::kw_only(), py::arg("scenario") = py::none(),
        py::arg("seed") = 1, py::arg("robots") = py::none(), py::arg("duration") = py::none(),
        "One run of the robot simulator (the built-in Figure 4A scenario on the calibrated readings, or a "
        "scenario file), params "
        "overriding theta and/or rho. Returns the occupancy trace as a float64 array, one row per "
        "sample, columns t, outside, r0, r1, ... as in `swarmtune simulate --out trace.csv`.");
  m.def(
      "protocol_info",
      [](py::handle protocol, py::handle protocol_toml, py::handle trials) {
        const st::fitness::Protocol p = sp::protocol_of(protocol, protocol_toml, trials);
        py::list variants;
        for (const auto& v : p.variants)
          variants.append(py::dict(py::arg("name") = v.name, py::arg("trials") = v.trials));
        return py::dict(py::arg("name") = p.name, py::arg("total_trials") = st::fitness::total_trials(p),
                        py::arg("common_random_numbers") = p.common_random_numbers, py::arg("variants") = variants);
      },
      py::arg("protocol") = py::none(), py::kw_only(), py::arg("protocol_toml") = py::none(),
      py::arg("trials") = py::none(),
      "name, total_trials (the simulations one evaluation costs), common_random_numbers, variants.");
  m.def(
      "gene_bounds",
      [] {
        const st::ga::GeneBounds b = st::ga::GaConfig{}.bounds;
        return py::dict(py::arg("theta") = py::make_tuple(b.theta_min, b.theta_max),
                        py::arg("log10_rho") = py::make_tuple(b.rho_gene_min, b.rho_gene_max));
      },
      "The genotype box every optimiser searches: theta and log10_rho (the GA's defaults).");
  m.def(
      "repeat_seeds",
      [](py::handle master, py::handle repeat) {
        const st::ga::RepeatSeeds s =
            st::ga::repeat_seeds(sp::seed_of(master), static_cast<int>(sp::whole(repeat, "repeat", 0, 100000)));
        return py::dict(py::arg("training") = s.training, py::arg("start") = s.start,
                        py::arg("optimiser") = s.optimiser);
      },
      py::arg("seed"), py::arg("repeat"),
      "The seeds `swarmtune compare --seed SEED` gives repeat r: training (the evaluator's master "
      "seed), start and optimiser.");
  m.def(
      "start_point",
      [](py::handle master, py::handle repeat, const std::vector<std::pair<double, double>>& box) {
        return st::ga::start_point(sp::seed_of(master), static_cast<int>(sp::whole(repeat, "repeat", 0, 100000)),
                                   sp::checked_box(box));
      },
      py::arg("seed"), py::arg("repeat"), py::arg("box"),
      "The start point `swarmtune compare` gives repeat r in box = [(lo, hi), ...].");
  m.def(
      "quantile",
      [](py::handle values, double q) { return st::ga::quantile(sp::reals(values, "values"), sp::fraction(q)); },
      py::arg("values"), py::arg("q"), "Type-7 quantile, as compare's tables (NaN when empty).");
  m.def(
      "wilcoxon",
      [](py::handle a, py::handle b) {
        const std::vector<double> xa = sp::reals(a, "a"), xb = sp::reals(b, "b");
        sp::check_pairs(xa, xb);
        const auto w = st::ga::wilcoxon_signed_rank(xa, xb);
        return py::dict(py::arg("n") = w.n, py::arg("zeros") = w.zeros, py::arg("w_plus") = w.w_plus,
                        py::arg("w_minus") = w.w_minus, py::arg("w") = w.w, py::arg("p") = w.p,
                        py::arg("method") = w.method);
      },
      py::arg("a"), py::arg("b"), "Two-sided paired Wilcoxon signed-rank test of a − b, as compare's.");
  m.def(
      "holm", [](py::handle p) { return st::ga::holm(sp::probabilities(p)); }, py::arg("p"),
      "Holm's step-down adjustment of p-values, in the input's order.");
}
