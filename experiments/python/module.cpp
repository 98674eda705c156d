// The Python module `swarmtune` (pybind11): the evaluator and the simulator for Python drivers
// (experiments/optuna/) and notebooks, with the command line's numbers.
//
//   evaluate(params, *, trials, seed, threads, protocol, protocol_toml, engine, round, stream)
//       -> dict, the object `swarmtune evaluate --json` prints (evaluate_json: its text)
//   simulate(params=None, *, scenario, seed, robots, duration)
//       -> numpy float64 array, one row per sample: t, outside, r0, r1, ... (trace.csv's columns)
//
// Every argument is checked here, at the edge, through one set of conversions (to_real, to_int,
// to_seed, to_text, to_path, to_reals, to_box below): pybind11 hands each one over as the object
// Python passed (Arg), so that no value reaches C++ unchecked. A bad one raises TypeError (not a
// number, a numpy array of a shape other than (), None, a string where a number belongs),
// OverflowError (an int too large for a float), ValueError (out of range, not finite, empty) or
// FileNotFoundError (a missing file), whose message names the argument, its value (or its type
// and shape) and what is allowed; never a crash, never a silent NaN. The GIL is released while
// simulations run, so Python threads can drive several evaluations at once.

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

// An argument as Python passed it. pybind11 takes any object for it, so that the conversions
// below, not pybind11's own (which trust numpy's arrays to be numbers and name no argument), say
// what is wrong; help() and the signature line show Tag::name as its type.
template <typename Tag>
struct Arg {
  py::object object;
};
struct IntType {
  static constexpr auto name = py::detail::const_name("int");
};
struct OptionalIntType {
  static constexpr auto name = py::detail::const_name("Optional[int]");
};
struct OptionalFloatType {
  static constexpr auto name = py::detail::const_name("Optional[float]");
};
struct FloatType {
  static constexpr auto name = py::detail::const_name("float");
};
struct FloatsType {
  static constexpr auto name = py::detail::const_name("Sequence[float]");
};
struct BoxType {
  static constexpr auto name = py::detail::const_name("Sequence[Tuple[float, float]]");
};
struct DictType {
  static constexpr auto name = py::detail::const_name("dict");
};
struct OptionalDictType {
  static constexpr auto name = py::detail::const_name("Optional[dict]");
};
struct StrType {
  static constexpr auto name = py::detail::const_name("str");
};
struct OptionalStrType {
  static constexpr auto name = py::detail::const_name("Optional[str]");
};
struct OptionalPathType {
  static constexpr auto name = py::detail::const_name("Optional[Union[str, os.PathLike]]");
};
using Int = Arg<IntType>;
using OptionalInt = Arg<OptionalIntType>;
using Float = Arg<FloatType>;
using OptionalFloat = Arg<OptionalFloatType>;
using Floats = Arg<FloatsType>;
using Box = Arg<BoxType>;
using Dict = Arg<DictType>;
using OptionalDict = Arg<OptionalDictType>;
using Str = Arg<StrType>;
using OptionalStr = Arg<OptionalStrType>;
using OptionalPath = Arg<OptionalPathType>;

}  // namespace swarmtune::python

namespace pybind11::detail {
template <typename Tag>
struct type_caster<swarmtune::python::Arg<Tag>> {
  PYBIND11_TYPE_CASTER(swarmtune::python::Arg<Tag>, Tag::name);
  bool load(handle source, bool) {
    value.object = reinterpret_borrow<object>(source);
    return true;
  }
  static handle cast(const swarmtune::python::Arg<Tag>& arg, return_value_policy, handle) {
    return arg.object.inc_ref();
  }
};
}  // namespace pybind11::detail

namespace swarmtune::python {
namespace {

constexpr int kMaxTrials = 1'000'000;
constexpr int kMaxThreads = 4096;

// UTF-8 for a Python str; what UTF-8 cannot hold (a lone surrogate) as a \u escape.
std::string utf8_of(const py::handle& text) {
  PyObject* bytes = PyUnicode_AsEncodedString(text.ptr(), "utf-8", "backslashreplace");
  if (!bytes) {
    PyErr_Clear();
    return "?";
  }
  std::string out(PyBytes_AS_STRING(bytes), static_cast<std::size_t>(PyBytes_GET_SIZE(bytes)));
  Py_DECREF(bytes);
  return out;
}

[[noreturn]] void raise(PyObject* type, const std::string& message) {
  // Decoded with replacement: a message quoting a file name that is not UTF-8 still says its
  // own words rather than raising UnicodeDecodeError.
  PyObject* text = PyUnicode_DecodeUTF8(message.data(), static_cast<Py_ssize_t>(message.size()), "replace");
  if (!text) throw py::error_already_set();
  PyErr_SetObject(type, text);
  Py_DECREF(text);
  throw py::error_already_set();
}

std::string type_name(const py::handle& value) { return Py_TYPE(value.ptr())->tp_name; }

// numpy's types, looked up in sys.modules once numpy is there: a numpy value cannot exist before
// numpy is imported, and the module never imports it (so never releases the GIL for an import
// halfway through a conversion). All of it under the GIL.
struct NumpyTypes {
  PyTypeObject* ndarray = nullptr;
  PyTypeObject* integer = nullptr;          // numpy.integer: int8 … uint64, and timedelta64
  PyTypeObject* floating = nullptr;         // numpy.floating: float16 … longdouble
  PyTypeObject* complexfloating = nullptr;  // complex64 … clongdouble
  PyTypeObject* bool_ = nullptr;
  PyTypeObject* timedelta64 = nullptr;  // an integer to numpy, a duration with a unit to us
};

const NumpyTypes& numpy_types() {
  static NumpyTypes types;  // trivially constructed: no guard a second thread could wait on
  static bool found = false;
  if (found) return types;
  PyObject* numpy = PyImport_GetModule(py::str("numpy").ptr());  // sys.modules' entry, never an import
  if (!numpy) {
    PyErr_Clear();
    return types;
  }
  const auto type = [numpy](const char* name) -> PyTypeObject* {
    PyObject* t = PyObject_GetAttrString(numpy, name);  // kept for the interpreter's lifetime
    if (t && PyType_Check(t)) return reinterpret_cast<PyTypeObject*>(t);
    Py_XDECREF(t);
    PyErr_Clear();
    return nullptr;
  };
  types = {type("ndarray"),         type("integer"), type("floating"),
           type("complexfloating"), type("bool_"),   type("timedelta64")};
  found = types.ndarray != nullptr;  // numpy halfway through its own import: look again next time
  Py_DECREF(numpy);
  return types;
}

bool is_a(const py::handle& value, PyTypeObject* type) { return type && PyObject_TypeCheck(value.ptr(), type); }
bool is_array(const py::handle& value) { return is_a(value, numpy_types().ndarray); }

// How a message shows a value: its repr, shortened; an int too long for a readable repr (or for
// Python's 4300-digit limit) by its size; an array of more than one value by its shape and dtype;
// an object whose repr fails by its type.
std::string text_of(const py::handle& value) {
  if (PyLong_Check(value.ptr())) {
    const py::handle int_type(reinterpret_cast<PyObject*>(&PyLong_Type));  // int.bit_length, not an override's
    const std::size_t bits = py::int_(int_type.attr("bit_length")(value)).cast<std::size_t>();
    if (bits > 256) return fmt::format("{} of {} bits", value < py::int_(0) ? "a negative int" : "an int", bits);
  }
  if (is_array(value)) {
    const auto array = py::reinterpret_borrow<py::array>(value);
    if (array.ndim() != 0)
      return fmt::format("an array of shape {} ({})", utf8_of(py::repr(value.attr("shape"))),
                         utf8_of(py::str(array.dtype())));
  }
  PyObject* repr = PyObject_Repr(value.ptr());
  if (!repr) {
    PyErr_Clear();
    return fmt::format("a {} object", type_name(value));
  }
  std::string text = utf8_of(py::handle(repr));
  Py_DECREF(repr);
  constexpr std::size_t kLongest = 100;
  if (text.size() > kLongest) {
    std::size_t cut = kLongest - 20;
    while (cut > 0 && (static_cast<unsigned char>(text[cut]) & 0xC0) == 0x80) --cut;  // not inside a UTF-8 character
    text = fmt::format("{}… ({} bytes)", text.substr(0, cut), text.size());
  }
  return text;
}

// A value with its type, for the messages of TypeError: "'0.5' (str)".
std::string typed_text_of(const py::handle& value) {
  if (is_array(value) && py::reinterpret_borrow<py::array>(value).ndim() != 0) return text_of(value);
  return fmt::format("{} ({})", text_of(value), type_name(value));
}

// What a number argument may be, for the messages of TypeError.
constexpr std::string_view kNumberKinds = "an int or a float (numpy's numbers and arrays of shape () too)";

// `value` with numpy arrays of shape () unwrapped to the one value they hold; an array of any
// other shape is a TypeError, as one value was asked for.
py::object scalar_of(const py::handle& value, std::string_view field, std::string_view wanted) {
  py::object v = py::reinterpret_borrow<py::object>(value);
  for (int depth = 0; is_array(v); ++depth) {
    if (py::reinterpret_borrow<py::array>(v).ndim() != 0 || depth == 4)
      raise(PyExc_TypeError,
            fmt::format("{} = {}: must be {}; an array stands for one only with shape ()", field, text_of(v), wanted));
    v = v[py::tuple()];  // the value an array of shape () holds: a numpy scalar (or, dtype object, the object)
  }
  return v;
}

enum class Kind { whole, real, boolean, complex, other };

// What a number (a scalar_of) is: bools are not numbers here (True is no θ, nor a seed).
Kind kind_of(const py::handle& v) {
  if (PyBool_Check(v.ptr()) || is_a(v, numpy_types().bool_)) return Kind::boolean;
  if (PyLong_Check(v.ptr())) return Kind::whole;
  if (PyFloat_Check(v.ptr()) || is_a(v, numpy_types().floating)) return Kind::real;  // numpy.float64 is a float
  if (is_a(v, numpy_types().timedelta64)) return Kind::other;
  if (is_a(v, numpy_types().integer)) return Kind::whole;
  if (PyComplex_Check(v.ptr()) || is_a(v, numpy_types().complexfloating)) return Kind::complex;
  return Kind::other;
}

// The int of a whole number (numpy.int64(7) → 7), through __index__, whose answer is checked.
py::int_ int_of(const py::handle& v, std::string_view field) {
  PyObject* number = PyNumber_Index(v.ptr());
  if (!number) {
    PyErr_Clear();
    raise(PyExc_TypeError, fmt::format("{} = {}: has no integer value", field, typed_text_of(v)));
  }
  return py::reinterpret_steal<py::int_>(number);
}

[[noreturn]] void not_a_number(const py::handle& value, const py::handle& v, std::string_view field,
                               std::string_view wanted) {
  const Kind kind = kind_of(v);
  const std::string_view why = kind == Kind::boolean ? ", not a bool" : kind == Kind::complex ? ", not complex" : "";
  raise(PyExc_TypeError, fmt::format("{} = {}: must be {}{}", field, typed_text_of(value), wanted, why));
}

enum class Finite { required, infinity_allowed, anything };

// A real number: an int, a float, any numpy integer or floating scalar or an array of shape ()
// of one; not a bool, not complex. Finite where `finite` says so (ValueError), an int beyond
// a float's range an OverflowError.
double to_real(const py::handle& value, std::string_view field, Finite finite = Finite::required) {
  const py::object v = scalar_of(value, field, "a number");
  double x = 0.0;
  switch (kind_of(v)) {
    case Kind::whole: {
      const py::int_ number = int_of(v, field);
      x = PyLong_AsDouble(number.ptr());
      if (x == -1.0 && PyErr_Occurred()) {
        PyErr_Clear();
        raise(PyExc_OverflowError, fmt::format("{} = {}: too large for a float (at most {:g} in size)", field,
                                               text_of(value), std::numeric_limits<double>::max()));
      }
      break;
    }
    case Kind::real: {
      if (PyFloat_Check(v.ptr())) {
        x = PyFloat_AS_DOUBLE(v.ptr());
        break;
      }
      PyObject* f = PyNumber_Float(v.ptr());  // float16, float32, longdouble
      if (!f) {
        PyErr_Clear();
        raise(PyExc_OverflowError, fmt::format("{} = {}: does not fit in a float", field, typed_text_of(value)));
      }
      x = PyFloat_AS_DOUBLE(f);
      Py_DECREF(f);
      break;
    }
    default: not_a_number(value, v, field, fmt::format("a number: {}", kNumberKinds));
  }
  if (finite == Finite::required && !std::isfinite(x))
    raise(PyExc_ValueError, fmt::format("{} = {}: must be finite", field, text_of(value)));
  if (finite == Finite::infinity_allowed && std::isnan(x))
    raise(PyExc_ValueError, fmt::format("{} = {}: must be a number (inf allowed)", field, text_of(value)));
  return x;
}

// A whole number: an int, a numpy integer or an array of shape () of one (never a bool, a float
// or a float-like: TypeError), in [lo, hi] (ValueError, however large).
long long to_int(const py::handle& value, std::string_view field, long long lo, long long hi,
                 std::string_view what = {}) {
  const std::string range = fmt::format("[{}, {}]{}", lo, hi, what.empty() ? "" : fmt::format(" ({})", what));
  const py::object v = scalar_of(value, field, fmt::format("a whole number (int) in {}", range));
  if (kind_of(v) != Kind::whole) not_a_number(value, v, field, fmt::format("a whole number (int) in {}", range));
  const py::int_ number = int_of(v, field);
  if (!(number >= py::int_(lo) && number <= py::int_(hi)))
    raise(PyExc_ValueError, fmt::format("{} = {}: must be in {}", field, text_of(value), range));
  return number.cast<long long>();
}

// A seed: a whole number in [0, 2^64 − 1], as the CLI's --seed. A float, whole or not, is a
// number but no seed: ValueError, as a seed out of range; anything else a TypeError.
std::uint64_t to_seed(const py::handle& value, std::string_view field = "seed") {
  const auto limit = std::numeric_limits<std::uint64_t>::max();
  const std::string wanted = fmt::format("a whole number in [0, {}]", limit);
  const py::object v = scalar_of(value, field, wanted);
  const Kind kind = kind_of(v);
  if (kind == Kind::real) raise(PyExc_ValueError, fmt::format("{} = {}: must be {}", field, text_of(value), wanted));
  if (kind != Kind::whole) not_a_number(value, v, field, wanted);
  const py::int_ number = int_of(v, field);
  if (!(number >= py::int_(0) && number <= py::int_(limit)))
    raise(PyExc_ValueError, fmt::format("{} = {}: must be {}", field, text_of(value), wanted));
  return number.cast<std::uint64_t>();
}

// Text: a str (numpy.str_ too) that UTF-8 can hold.
std::string to_text(const py::handle& value, std::string_view field, std::string_view wanted) {
  if (!PyUnicode_Check(value.ptr()))
    raise(PyExc_TypeError, fmt::format("{} = {}: must be {}", field, typed_text_of(value), wanted));
  Py_ssize_t size = 0;
  const char* text = PyUnicode_AsUTF8AndSize(value.ptr(), &size);
  if (!text) {
    PyErr_Clear();
    raise(PyExc_ValueError, fmt::format("{} = {}: not text UTF-8 can hold (a lone surrogate); must be {}", field,
                                        text_of(value), wanted));
  }
  return {text, static_cast<std::size_t>(size)};
}

// The items of a sequence argument: a list, a tuple, any other iterable but text, bytes and a
// mapping, or a numpy array of shape (n,) (ndim 1) or (n, m) (ndim 2: its rows).
std::vector<py::object> items_of(const py::handle& value, std::string_view field, int ndim, std::string_view wanted) {
  const bool text = PyUnicode_Check(value.ptr()) || PyBytes_Check(value.ptr()) || PyByteArray_Check(value.ptr());
  const bool wrong_array = is_array(value) && py::reinterpret_borrow<py::array>(value).ndim() != ndim;
  if (text || wrong_array || PyDict_Check(value.ptr()) || value.is_none())
    raise(PyExc_TypeError, fmt::format("{} = {}: must be {}", field, typed_text_of(value), wanted));
  PyObject* iterator = PyObject_GetIter(value.ptr());
  if (!iterator) {
    PyErr_Clear();
    raise(PyExc_TypeError, fmt::format("{} = {}: must be {}", field, typed_text_of(value), wanted));
  }
  std::vector<py::object> items;
  while (PyObject* item = PyIter_Next(iterator)) items.push_back(py::reinterpret_steal<py::object>(item));
  Py_DECREF(iterator);
  if (PyErr_Occurred()) throw py::error_already_set();  // the iterable's own error, as it raised it
  return items;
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
                                       typed_text_of(params), kParamsHelp));
  for (const auto& [key, value] : py::reinterpret_borrow<py::dict>(params)) {
    if (!PyUnicode_Check(key.ptr()))
      raise(PyExc_ValueError, fmt::format("params: unknown key {}; {}", typed_text_of(key), kParamsHelp));
    const std::string name = utf8_of(key);
    const std::string field = fmt::format("params['{}']", name);
    if (name == "theta") {
      const double x = to_real(value, field);
      if (x < 0.0 || x > 1.0)
        raise(PyExc_ValueError, fmt::format("{} = {}: must be in [0, 1] (θ, the leave probability "
                                            "of a robot alone)",
                                            field, text_of(value)));
      p.theta = x;
    } else if (name == "rho" || name == "log10_rho") {
      if (p.rho) raise(PyExc_ValueError, "params: give rho or log10_rho, not both");
      const double x = to_real(value, field);
      if (name == "rho" && x < 0.0)
        raise(PyExc_ValueError, fmt::format("{} = {}: must be >= 0 (ρ, the weight of the density "
                                            "estimate)",
                                            field, text_of(value)));
      p.rho = name == "rho" ? x : std::pow(10.0, x);
      if (!std::isfinite(*p.rho))
        raise(PyExc_ValueError, fmt::format("{} = {}: 10^{} is not finite", field, text_of(value), x));
    } else if (sim::is_setting_key(name)) {
      p.extra.push_back({name, to_real(value, field)});  // the scenario's own checks follow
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

// A file: a str or an os.PathLike (not None: the callers take None as "the built-in one").
std::string to_path(const py::handle& value, std::string_view field) {
  if (!PyUnicode_Check(value.ptr()) && !py::hasattr(value, "__fspath__"))
    raise(PyExc_TypeError,
          fmt::format("{} = {}: must be a path (str or os.PathLike) or None", field, typed_text_of(value)));
  // The file system's bytes (os.fsencode: what Python's own open() would use), and the text
  // the messages show (os.fsdecode).
  py::object os = py::module_::import("os"), encoded, shown;
  try {
    const py::object path = os.attr("fspath")(value);
    encoded = os.attr("fsencode")(path);
    shown = os.attr("fsdecode")(path);
  } catch (py::error_already_set& e) {
    raise(PyExc_TypeError, fmt::format("{} = {}: not a path: {}", field, typed_text_of(value), e.what()));
  }
  const std::string path(PyBytes_AS_STRING(encoded.ptr()), static_cast<std::size_t>(PyBytes_GET_SIZE(encoded.ptr())));
  const std::string text = utf8_of(shown);
  if (path.find('\0') != std::string::npos)
    raise(PyExc_ValueError, fmt::format("{} = {}: a path cannot hold a NUL character", field, text_of(shown)));
  if (path.empty()) raise(PyExc_FileNotFoundError, fmt::format("{} = '': no such file (an empty path)", field));
  // Python's own classes: a directory is IsADirectoryError, anything else not a file (a FIFO, a
  // device) a ValueError saying what it is, a missing path FileNotFoundError.
  std::error_code ec;
  const std::filesystem::file_status st = std::filesystem::status(path, ec);
  if (st.type() == std::filesystem::file_type::not_found || (ec && !std::filesystem::exists(st)))
    raise(PyExc_FileNotFoundError, fmt::format("{} = '{}': no such file", field, text));
  if (st.type() == std::filesystem::file_type::directory)
    raise(PyExc_IsADirectoryError, fmt::format("{} = '{}': is a directory; it must name a file", field, text));
  if (st.type() != std::filesystem::file_type::regular)
    raise(PyExc_ValueError, fmt::format("{} = '{}': not a regular file (a FIFO, a device or a socket); it must name a "
                                        "file",
                                        field, text));
  return path;
}

// The protocol: a file, TOML text or the paper's (built in); `trials` per variant if given.
fitness::Protocol protocol_of(const py::handle& path, const py::handle& toml, const py::handle& trials) {
  if (!path.is_none() && !toml.is_none())
    raise(PyExc_ValueError, "protocol and protocol_toml: give one of them (or neither: the paper's)");
  fitness::Protocol protocol;
  if (!toml.is_none()) {
    protocol = fitness::parse_protocol(to_text(toml, "protocol_toml", "TOML text (str) or None"), "protocol_toml");
  } else if (!path.is_none()) {
    protocol = fitness::load_protocol(to_path(path, "protocol"));
  } else {
    protocol = fitness::paper_protocol();
  }
  if (!trials.is_none())
    fitness::override_trials(protocol, static_cast<int>(to_int(trials, "trials", 1, kMaxTrials, "per variant")));
  fitness::validate(protocol);
  return protocol;
}

sim::Stream stream_of(const py::handle& value) {
  constexpr std::string_view kStreams = "'trial' (training trials) or 'held_out' (the held-out re-evaluation's)";
  const std::string name = to_text(value, "stream", fmt::format("a str: {}", kStreams));
  if (name == "trial") return sim::Stream::trial;
  if (name == "held_out") return sim::Stream::held_out;
  raise(PyExc_ValueError, fmt::format("stream = {}: must be {}", text_of(value), kStreams));
}

std::string engine_of(const py::handle& value) {
  const std::vector<std::string> engines = cli::engine_names();
  const std::string engine =
      to_text(value, "engine", fmt::format("a str, the name of an engine: {}", fmt::join(engines, ", ")));
  if (std::find(engines.begin(), engines.end(), engine) == engines.end())
    raise(PyExc_ValueError,
          fmt::format("engine = {}: unknown engine; valid engines: {}", text_of(value), fmt::join(engines, ", ")));
  return engine;
}

// What `swarmtune evaluate --json` computes for these arguments (experiments/commands/evaluate.cpp).
nlohmann::json evaluate_report(const py::handle& params, const py::handle& trials, const py::handle& seed,
                               const py::handle& threads, const py::handle& protocol_path,
                               const py::handle& protocol_toml, const py::handle& engine_name, const py::handle& round,
                               const py::handle& stream) {
  const fitness::Candidate candidate = candidate_of(params);
  const fitness::Protocol protocol = protocol_of(protocol_path, protocol_toml, trials);
  fitness::EvaluatorOptions options;
  options.seed = to_seed(seed);
  options.threads = static_cast<int>(to_int(threads, "threads", 0, kMaxThreads, "0 = all hardware threads"));
  const auto r = to_seed(round, "round");
  const sim::Stream purpose = stream_of(stream);
  const std::string engine = engine_of(engine_name);
  options.engine = engine;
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

py::array_t<double> simulate(const OptionalDict& params_arg, const OptionalPath& scenario_arg, const Int& seed_arg,
                             const OptionalInt& robots_arg, const OptionalFloat& duration_arg) {
  const py::handle scenario_path = scenario_arg.object, robots = robots_arg.object, duration = duration_arg.object;
  const Params p = params_of(params_arg.object);
  sim::Scenario scenario =
      scenario_path.is_none() ? sim::figure4a_scenario() : sim::load_scenario(to_path(scenario_path, "scenario"));
  // The built-in scenario on the default readings, as `swarmtune simulate` runs it; a file, its own.
  if (scenario_path.is_none()) sim::apply_readings(scenario, sim::kDefaultReadings);
  if (p.theta) scenario.controller.theta = *p.theta;
  if (p.rho) scenario.controller.rho = *p.rho;
  for (const fitness::Setting& setting : p.extra) sim::apply_setting(scenario, setting.key, setting.value);
  if (!robots.is_none()) scenario.robots = static_cast<int>(to_int(robots, "robots", 1, 100000));
  if (!duration.is_none()) {
    const double d = to_real(duration, "duration");
    if (d < 1e-3 || d > 1e9)
      raise(PyExc_ValueError, fmt::format("duration = {}: must be in [0.001, 1e9] (s)", text_of(duration)));
    scenario.duration = d;
  }
  sim::validate(scenario);
  const std::uint64_t s = to_seed(seed_arg.object);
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

constexpr std::string_view kSequenceKinds = "a sequence of numbers (a list, a tuple or a numpy array of shape (n,))";

// A sequence of numbers for the statistics helpers: ∞ allowed (compare's "never reached"), NaN
// not (it has no place in an order, so no quantile, rank or sign).
std::vector<double> to_reals(const py::handle& values, std::string_view field) {
  std::vector<double> out;
  for (const py::object& v : items_of(values, field, 1, kSequenceKinds))
    out.push_back(to_real(v, fmt::format("{}[{}]", field, out.size()), Finite::infinity_allowed));
  return out;
}

// quantile's q: a fraction, never clamped.
double fraction_of(const py::handle& value) {
  const double q = to_real(value, "q", Finite::anything);
  if (!(q >= 0.0 && q <= 1.0)) raise(PyExc_ValueError, fmt::format("q = {}: must be in [0, 1]", text_of(value)));
  return q;
}

double quantile(const py::handle& values, const py::handle& q_arg) {
  const std::vector<double> x = to_reals(values, "values");
  const double q = fraction_of(q_arg);
  if (x.empty()) raise(PyExc_ValueError, "values = []: a quantile needs at least one value");
  const double answer = ga::quantile(x, q);
  // Only an interpolation from −∞ to +∞ has no value (ga::quantile answers ±∞ for the others).
  if (std::isnan(answer))
    raise(PyExc_ValueError, fmt::format("values: the {} quantile lies between -inf and inf, which has no value", q));
  return answer;
}

// wilcoxon's pairs: as many in a as in b, at least one, and every difference a sign (inf − inf
// has none).
void check_pairs(const std::vector<double>& a, const std::vector<double>& b) {
  if (a.size() != b.size())
    raise(PyExc_ValueError, fmt::format("a has {} values and b {}: the test pairs them, one each", a.size(), b.size()));
  if (a.empty()) raise(PyExc_ValueError, "a = [] and b = []: the test needs at least one pair");
  for (std::size_t i = 0; i < a.size(); ++i)
    if (std::isnan(a[i] - b[i]))
      raise(PyExc_ValueError, fmt::format("a[{0}] − b[{0}] = {1} − {2}: the difference has no sign", i, a[i], b[i]));
}

// holm's p-values: probabilities (none: no adjustment, []).
std::vector<double> probabilities(const py::handle& values) {
  std::vector<double> p = to_reals(values, "p");
  for (std::size_t i = 0; i < p.size(); ++i)
    if (!(p[i] >= 0.0 && p[i] <= 1.0)) raise(PyExc_ValueError, fmt::format("p[{}] = {}: must be in [0, 1]", i, p[i]));
  return p;
}

// start_point's box: one (lo, hi) per parameter, finite, lo < hi, hi − lo finite (a uniform
// draw across a wider one would be ∞ or NaN).
std::vector<std::pair<double, double>> to_box(const py::handle& value) {
  constexpr std::string_view kBox = "a sequence of (lo, hi) pairs of numbers, one per parameter";
  std::vector<std::pair<double, double>> box;
  for (const py::object& pair : items_of(value, "box", 2, kBox)) {
    const std::string field = fmt::format("box[{}]", box.size());
    const std::vector<py::object> bounds = items_of(pair, field, 1, "a (lo, hi) pair of numbers");
    if (bounds.size() != 2)
      raise(PyExc_ValueError, fmt::format("{} = {}: must be a (lo, hi) pair of numbers, not {} values", field,
                                          text_of(pair), bounds.size()));
    const double lo = to_real(bounds[0], field + "[0]"), hi = to_real(bounds[1], field + "[1]");
    if (!(lo < hi) || !std::isfinite(hi - lo))
      raise(PyExc_ValueError,
            fmt::format("{} = ({}, {}): must be finite with lo < hi (and hi − lo a finite float)", field, lo, hi));
    box.emplace_back(lo, hi);
  }
  if (box.empty()) raise(PyExc_ValueError, "box = []: needs one (lo, hi) per parameter");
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

  const auto json_loads = [](const nlohmann::json& j) {
    return py::dict(py::module_::import("json").attr("loads")(j.dump()));
  };
  m.def(
      "evaluate",
      [json_loads](const sp::Dict& params, const sp::OptionalInt& trials, const sp::Int& seed, const sp::Int& threads,
                   const sp::OptionalPath& protocol, const sp::OptionalStr& protocol_toml, const sp::Str& engine,
                   const sp::Int& round, const sp::Str& stream) {
        return json_loads(sp::evaluate_report(params.object, trials.object, seed.object, threads.object,
                                              protocol.object, protocol_toml.object, engine.object, round.object,
                                              stream.object));
      },
      py::arg("params"), py::kw_only(), py::arg("trials") = py::none(), py::arg("seed") = 1, py::arg("threads") = 0,
      py::arg("protocol") = py::none(), py::arg("protocol_toml") = py::none(), py::arg("engine") = "robot",
      py::arg("round") = 0, py::arg("stream") = "trial",
      "The paper's fitness of one genotype, params = {'theta': T, 'rho': R} (or 'log10_rho'), on a "
      "protocol (None: the paper's; a file; or protocol_toml text), `trials` per variant. Returns the "
      "dict that `swarmtune evaluate --json` prints for the same arguments. round and stream "
      "('trial' | 'held_out') pick the trials, as the optimisers do. Numbers may be numpy's (scalars "
      "or arrays of shape ()); a bad argument raises TypeError, ValueError or OverflowError naming it.");
  m.def(
      "evaluate_json",
      [](const sp::Dict& params, const sp::OptionalInt& trials, const sp::Int& seed, const sp::Int& threads,
         const sp::OptionalPath& protocol, const sp::OptionalStr& protocol_toml, const sp::Str& engine,
         const sp::Int& round, const sp::Str& stream) {
        return sp::evaluate_report(params.object, trials.object, seed.object, threads.object, protocol.object,
                                   protocol_toml.object, engine.object, round.object, stream.object)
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
      [](const sp::OptionalPath& protocol, const sp::OptionalStr& protocol_toml, const sp::OptionalInt& trials) {
        const st::fitness::Protocol p = sp::protocol_of(protocol.object, protocol_toml.object, trials.object);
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
      [](const sp::Int& seed, const sp::Int& repeat) {
        const std::uint64_t master = sp::to_seed(seed.object);
        const st::ga::RepeatSeeds s =
            st::ga::repeat_seeds(master, static_cast<int>(sp::to_int(repeat.object, "repeat", 0, 100000)));
        return py::dict(py::arg("training") = s.training, py::arg("start") = s.start,
                        py::arg("optimiser") = s.optimiser);
      },
      py::arg("seed"), py::arg("repeat"),
      "The seeds `swarmtune compare --seed SEED` gives repeat r: training (the evaluator's master "
      "seed), start and optimiser.");
  m.def(
      "start_point",
      [](const sp::Int& seed, const sp::Int& repeat, const sp::Box& box) {
        const std::uint64_t master = sp::to_seed(seed.object);
        const int r = static_cast<int>(sp::to_int(repeat.object, "repeat", 0, 100000));
        return st::ga::start_point(master, r, sp::to_box(box.object));
      },
      py::arg("seed"), py::arg("repeat"), py::arg("box"),
      "The start point `swarmtune compare` gives repeat r in box = [(lo, hi), ...].");
  m.def(
      "quantile", [](const sp::Floats& values, const sp::Float& q) { return sp::quantile(values.object, q.object); },
      py::arg("values"), py::arg("q"),
      "Type-7 quantile, as compare's tables; inf allowed, NaN and an empty sequence a ValueError.");
  m.def(
      "wilcoxon",
      [](const sp::Floats& a, const sp::Floats& b) {
        const std::vector<double> xa = sp::to_reals(a.object, "a"), xb = sp::to_reals(b.object, "b");
        sp::check_pairs(xa, xb);
        const auto w = st::ga::wilcoxon_signed_rank(xa, xb);
        return py::dict(py::arg("n") = w.n, py::arg("zeros") = w.zeros, py::arg("w_plus") = w.w_plus,
                        py::arg("w_minus") = w.w_minus, py::arg("w") = w.w, py::arg("p") = w.p,
                        py::arg("method") = w.method);
      },
      py::arg("a"), py::arg("b"),
      "Two-sided paired Wilcoxon signed-rank test of a − b, as compare's (at least one pair).");
  m.def(
      "holm", [](const sp::Floats& p) { return st::ga::holm(sp::probabilities(p.object)); }, py::arg("p"),
      "Holm's step-down adjustment of p-values, in the input's order (none: []).");
}
