// The Python module `swarmtune` (pybind11): the evaluator and the simulator for Python drivers
// (experiments/optuna/) and notebooks, with the command line's numbers.
//
//   evaluate(params, *, trials, seed, threads, protocol, protocol_toml, engine, round, stream)
//       -> dict, the object `swarmtune evaluate --json` prints (evaluate_json: its text)
//   simulate(params=None, *, scenario, seed, robots, duration)
//       -> numpy float64 array, one row per sample: t, outside, r0, r1, ... (trace.csv's columns)
//   optimize(fn, space, *, optimizer, budget, seed, direction, out, replace, population) -> dict,
//       and AskTell(space, ...) with ask() / tell(params, value): any optimiser of ga/optimiser.h
//       on a Python callable over a program's space (the section "The optimisers for a Python
//       callable" below)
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
#include <memory>
#include <optional>
#include <span>
#include <string>
#include <string_view>
#include <vector>

#include <fmt/format.h>
#include <fmt/ranges.h>

#include "experiments/commands/common.h"
#include "experiments/commands/objective_flags.h"
#include "fitness/evaluator.h"
#include "fitness/protocol.h"
#include "ga/ask_tell.h"
#include "ga/config.h"
#include "ga/optimiser.h"
#include "ga/repeat_seeds.h"
#include "ga/run_log.h"
#include "ga/space.h"
#include "ga/statistics.h"
#include "sim/io.h"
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
struct PathType {
  static constexpr auto name = py::detail::const_name("Union[str, os.PathLike]");
};
struct BoolType {
  static constexpr auto name = py::detail::const_name("bool");
};
struct CallableType {
  static constexpr auto name = py::detail::const_name("Callable[[dict], float]");
};
struct SpaceType {
  static constexpr auto name = py::detail::const_name("Union[dict, str, os.PathLike]");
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
using Path = Arg<PathType>;
using Bool = Arg<BoolType>;
using Callable = Arg<CallableType>;
using Space = Arg<SpaceType>;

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
// A str or an os.PathLike as the file system's bytes (os.fsencode: what Python's own open()
// would use) and the text the messages show (os.fsdecode); anything else a TypeError saying it
// must be `wanted`, a NUL a ValueError.
struct PathText {
  std::string bytes, text;
};
PathText path_text(const py::handle& value, std::string_view field, std::string_view wanted) {
  if (!PyUnicode_Check(value.ptr()) && !py::hasattr(value, "__fspath__"))
    raise(PyExc_TypeError, fmt::format("{} = {}: must be {}", field, typed_text_of(value), wanted));
  py::object os = py::module_::import("os"), encoded, shown;
  try {
    const py::object path = os.attr("fspath")(value);
    encoded = os.attr("fsencode")(path);
    shown = os.attr("fsdecode")(path);
  } catch (py::error_already_set& e) {
    raise(PyExc_TypeError, fmt::format("{} = {}: not a path: {}", field, typed_text_of(value), e.what()));
  }
  PathText p{{PyBytes_AS_STRING(encoded.ptr()), static_cast<std::size_t>(PyBytes_GET_SIZE(encoded.ptr()))},
             utf8_of(shown)};
  if (p.bytes.find('\0') != std::string::npos)
    raise(PyExc_ValueError, fmt::format("{} = {}: a path cannot hold a NUL character", field, text_of(shown)));
  return p;
}

std::string to_path(const py::handle& value, std::string_view field) {
  const auto [path, text] = path_text(value, field, "a path (str or os.PathLike) or None");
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

// ---------------------------------------------------------------------------------------------
// The optimisers for a Python callable: optimize(fn, space, ...) runs one in this thread, fn
// called for each candidate; AskTell hands the candidates out (ga/ask_tell.h). Both search a
// program's space (ga/space.h, GaConfig::program_names): its parameters by their own names,
// integers as int, a categorical as its choice (str). The optimisers maximise: a minimised fn is
// negated where they see it and negated back in everything this layer returns and writes, so
// the user sees fn's own values with the direction recorded.

constexpr long long kMaxBudget = 1'000'000'000'000LL;      // evaluations: the CLI's --budget bound
constexpr long long kUnlimited = 1'000'000'000'000'000LL;  // an AskTell without a budget
constexpr const char* kPythonEngine = "python";            // best.json's engine: the objective was a callable

using ga::Direction;  // fn's direction; the log below holds fn's own values whichever it is
using ga::to_string;

Direction direction_of(const py::handle& value) {
  constexpr std::string_view kDirections = "'maximize' or 'minimize'";
  const std::string d = to_text(value, "direction", fmt::format("a str: {}", kDirections));
  if (d == "maximize") return Direction::maximize;
  if (d == "minimize") return Direction::minimize;
  raise(PyExc_ValueError, fmt::format("direction = {}: must be {}", text_of(value), kDirections));
}

bool to_bool(const py::handle& value, std::string_view field) {
  if (!PyBool_Check(value.ptr()))
    raise(PyExc_TypeError, fmt::format("{} = {}: must be a bool (True or False)", field, typed_text_of(value)));
  return value.ptr() == Py_True;
}

// A path that need not exist yet (a run folder): a str or an os.PathLike, as the file system's
// bytes, not empty, no NUL.
std::string to_folder(const py::handle& value, std::string_view field) {
  std::string path = path_text(value, field, "a folder's path (str or os.PathLike) or None").bytes;
  if (path.empty()) raise(PyExc_ValueError, fmt::format("{} = '': give the run folder's path", field));
  return path;
}

constexpr std::string_view kSpaceHelp =
    "a dict {name: (low, high)} for a real, or {name: {'type': 'real' | 'integer' | 'log' | 'categorical', "
    "'low': .., 'high': .., 'choices': [str, ...], 'default': ..}}, or the path of a space file (TOML "
    "[[parameters]], docs/parameters.md)";

// One entry of a space dict as a parameter of a program's space: (low, high) or a dict.
ga::Parameter parameter_of(const std::string& name, const py::handle& entry, const std::string& field) {
  ga::Parameter p;
  p.name = name;
  std::optional<py::object> low, high, choices, fallback;
  if (PyDict_Check(entry.ptr())) {
    static constexpr std::string_view kKeys[] = {"type", "low", "high", "choices", "default"};
    std::string type = "";
    for (const auto& [key, value] : py::reinterpret_borrow<py::dict>(entry)) {
      const std::string k = PyUnicode_Check(key.ptr()) ? utf8_of(key) : std::string();
      if (std::find(std::begin(kKeys), std::end(kKeys), k) == std::end(kKeys))
        raise(PyUnicode_Check(key.ptr()) ? PyExc_ValueError : PyExc_TypeError,
              fmt::format("{}: unknown key {}; allowed: type, low, high, choices, default", field, typed_text_of(key)));
      const py::object v = py::reinterpret_borrow<py::object>(value);
      if (k == "type") type = to_text(v, field + "['type']", "a str: 'real', 'integer', 'log' or 'categorical'");
      else if (k == "low") low = v;
      else if (k == "high") high = v;
      else if (k == "choices") choices = v;
      else fallback = v;
    }
    if (type.empty()) type = choices ? "categorical" : "real";
    if (type == "integer") p.type = ga::ParameterType::integer;
    else if (type == "log") p.scale = ga::Scale::log10;
    else if (type == "categorical") p.type = ga::ParameterType::categorical;
    else if (type != "real")
      raise(PyExc_ValueError, fmt::format("{}['type'] = '{}': must be 'real', 'integer', 'log' (a real searched "
                                          "on a log scale) or 'categorical'",
                                          field, type));
  } else if (PyTuple_Check(entry.ptr()) || PyList_Check(entry.ptr()) || is_array(entry)) {
    const std::vector<py::object> bounds = items_of(entry, field, 1, "a (low, high) pair of numbers");
    if (bounds.size() != 2)
      raise(PyExc_ValueError,
            fmt::format("{} = {}: a real's (low, high) is two numbers, not {}", field, text_of(entry), bounds.size()));
    low = bounds[0];
    high = bounds[1];
  } else {
    raise(PyExc_TypeError, fmt::format("{} = {}: must be (low, high) or a dict; the space is {}", field,
                                       typed_text_of(entry), kSpaceHelp));
  }
  const std::string kind = std::string(ga::to_string(p.type)) + (p.scale == ga::Scale::log10 ? " (log)" : "");
  if (p.type == ga::ParameterType::categorical) {
    if (low || high) raise(PyExc_ValueError, fmt::format("{}: a categorical has choices, not 'low' and 'high'", field));
    if (!choices) raise(PyExc_ValueError, fmt::format("{}: a categorical needs 'choices', a list of str", field));
    for (const py::object& c : items_of(*choices, field + "['choices']", 1, "a list of str")) {
      const std::string item = fmt::format("{}['choices'][{}]", field, p.choices.size());
      const std::string choice = to_text(c, item, "a str");
      if (!ga::is_plain_choice(choice))  // a space file's rule
        raise(PyExc_ValueError, fmt::format("{} = {}: {}", item, text_of(c), ga::kChoiceRule));
      p.choices.push_back(choice);
    }
    p.lo = 0.0;
    p.hi = static_cast<double>(p.choices.size());
    if (fallback) {
      const std::string d = to_text(*fallback, field + "['default']", "a str, one of the choices");
      const auto it = std::find(p.choices.begin(), p.choices.end(), d);
      if (it == p.choices.end())
        raise(PyExc_ValueError, fmt::format("{}['default'] = {}: must be one of the choices ({})", field,
                                            text_of(*fallback), fmt::join(p.choices, ", ")));
      p.default_value = static_cast<double>(it - p.choices.begin());
    }
  } else {
    if (choices) raise(PyExc_ValueError, fmt::format("{}: 'choices' is for a categorical, not a {}", field, kind));
    if (!low || !high) raise(PyExc_ValueError, fmt::format("{}: a {} parameter needs 'low' and 'high'", field, kind));
    p.lo = to_real(*low, field + "['low']");
    p.hi = to_real(*high, field + "['high']");
    if (!(p.lo < p.hi) || !std::isfinite(p.hi - p.lo))
      raise(PyExc_ValueError, fmt::format("{}: low = {}, high = {}: must have low < high (and high − low a finite "
                                          "float)",
                                          field, p.lo, p.hi));
    if (fallback) p.default_value = to_real(*fallback, field + "['default']");
  }
  p.sigma = 0.1 * (p.gene_hi() - p.gene_lo());     // as a space file's default (ga/config.cpp)
  ga::validate(p, field, /*program_names=*/true);  // the space file's rules: name, range, log, default
  return p;
}

// The space: a dict (parameter_of per entry, in its order) or a space file's path (the CLI's
// --space reader, [ga] settings included).
ga::GaConfig space_of(const py::handle& space) {
  if (PyUnicode_Check(space.ptr()) || py::hasattr(space, "__fspath__")) {
    cli::ObjectiveFlags flags;
    flags.space = to_path(space, "space");
    try {
      return cli::command_space(flags);
    } catch (const std::invalid_argument& e) {  // the file's refusal names the file and the field
      raise(PyExc_ValueError, fmt::format("space = {}: {}", text_of(space), e.what()));
    } catch (const std::runtime_error& e) {  // cannot be read
      raise(PyExc_OSError, fmt::format("space = {}: {}", text_of(space), e.what()));
    }
  }
  if (!PyDict_Check(space.ptr()))
    raise(PyExc_TypeError, fmt::format("space = {}: must be {}", typed_text_of(space), kSpaceHelp));
  ga::GaConfig config;
  config.program_names = true;
  for (const auto& [key, entry] : py::reinterpret_borrow<py::dict>(space)) {
    if (!PyUnicode_Check(key.ptr()))
      raise(PyExc_TypeError, fmt::format("space: key {}: a parameter's name must be a str", typed_text_of(key)));
    const std::string name = utf8_of(key);
    if (config.declared.size() == ga::kMaxParameters)
      raise(PyExc_ValueError, fmt::format("space: more than {} parameters", ga::kMaxParameters));
    config.declared.push_back(parameter_of(name, entry, fmt::format("space['{}']", name)));
  }
  if (config.declared.empty())
    raise(PyExc_ValueError, fmt::format("space = {{}}: declares no parameter; it must be {}", kSpaceHelp));
  return config;
}

// A candidate as fn gets it: {name: value} in the space's order; an integer's value an int, a
// categorical's its choice.
py::dict params_dict(const fitness::Candidate& candidate, const ga::GaConfig& space) {
  py::dict params;
  for (std::size_t i = 0; i < candidate.extra.size() && i < space.declared.size(); ++i) {
    const ga::Parameter& p = space.declared[i];
    const fitness::Setting& s = candidate.extra[i];
    py::str key(p.name);
    if (p.type == ga::ParameterType::categorical) params[key] = py::str(s.text);
    else if (p.type == ga::ParameterType::integer)
      params[key] = py::reinterpret_steal<py::object>(PyLong_FromDouble(s.value));
    else params[key] = py::float_(s.value);
  }
  return params;
}

// What fn (or a tell) gave for a point, checked: a finite number. `field` is made only for the
// message, so that a float, the common answer, costs no formatting.
template <typename Field>
double value_of(const py::handle& value, const Field& field) {
  if (PyFloat_CheckExact(value.ptr())) {
    const double x = PyFloat_AS_DOUBLE(value.ptr());
    if (std::isfinite(x)) return x;
  }
  return to_real(value, field(), Finite::required);
}

// The optimiser, its options and the search's settings, from optimize's or AskTell's arguments.
struct Search {
  ga::GaConfig space;
  std::string space_toml;  // the space as a file declares it (best.json records it)
  ga::OptimiserOptions options;
  ga::Optimiser optimiser;
  Direction direction = Direction::maximize;
  std::uint64_t seed = 1;
  fitness::Candidate start;  // each parameter's default, or the middle of its range
};

bool is_ga_name(const std::string& name) { return name == "ga" || name.rfind("ga+", 0) == 0; }

Search search_of(const py::handle& space, const py::handle& optimizer, const py::handle& seed,
                 const py::handle& direction, const py::handle& population) {
  Search s;
  s.space = space_of(space);
  const std::vector<std::string> names = ga::optimiser_names();
  const std::string name =
      to_text(optimizer, "optimizer", "a str, the name of an optimiser (ga, cmaes, xnes, LN_SBPLX, ...)");
  if (name == "irace")
    raise(PyExc_ValueError,
          "optimizer = 'irace': irace races over single seeded trials of an objective (instances), which a Python "
          "callable does not have; use ga, cmaes, xnes, an NLopt name (LN_SBPLX, ...), optuna-tpe or ga+NAME");
  if (std::find(names.begin(), names.end(), name) == names.end())
    raise(PyExc_ValueError,
          fmt::format("optimizer = {}: unknown; one of {}", text_of(optimizer), fmt::join(names, ", ")));
  s.seed = to_seed(seed);
  s.direction = direction_of(direction);
  if (!population.is_none()) {
    const int n = static_cast<int>(to_int(population, "population", 2, 100'000, "genotypes per generation"));
    if (is_ga_name(name)) {
      s.space.population = n;
      s.space.reevaluate_top = std::min(s.space.reevaluate_top, n);  // as evolve --population shrinks them
      s.space.hall_of_fame = std::min(s.space.hall_of_fame, s.space.reevaluate_top);
    } else if (name == "cmaes" || name == "xnes") {
      if (n < 5) raise(PyExc_ValueError, fmt::format("population = {}: {}'s λ must be in [5, 100000]", n, name));
      s.options.es_population = n;
    } else {
      raise(PyExc_ValueError,
            fmt::format("population = {}: for the GA (ga, ga+NAME), cmaes and xnes; {} has none", n, name));
    }
  }
  ga::validate(s.space);
  s.options.ga = s.space;
  ga::validate(s.options);
  s.optimiser = ga::make_optimiser(name, s.options);
  // As a space file would declare it: the GA's population and the [[parameters]] (to_toml's,
  // without the [ga] keys of the paper's gene, which a program's space does not use).
  const std::string toml = ga::to_toml(s.space);
  const std::size_t first = toml.find("\n[[parameters]]");
  s.space_toml = fmt::format("[ga]\npopulation = {}\n{}", s.space.population,
                             first == std::string::npos ? std::string() : toml.substr(first));
  for (const ga::Parameter& p : s.space.declared) {
    const double v = p.start_value();
    s.start.extra.push_back({p.name, v, p.type == ga::ParameterType::categorical ? p.text(v) : std::string()});
  }
  return s;
}

ga::OptimiseRequest request_of(const Search& s, long long budget) {
  ga::OptimiseRequest request;
  request.budget = budget;
  request.simulations_per_evaluation = 1;  // one call of fn
  request.seed = s.seed;
  request.start = ga::encode(s.start, s.space);  // where a local NLopt algorithm starts
  return request;
}

// An evaluation of fn's value as the optimisers see it (negated when minimising).
fitness::Evaluation evaluation_of(const fitness::Candidate& candidate, double value, Direction d) {
  fitness::Evaluation e;
  e.candidate = candidate;
  e.overall.fitness = ga::oriented(value, d);
  e.overall.trials = 1;
  e.simulations = 1;
  return e;
}

// A run folder's path, claimed: created if need be, locked while this writes, and refused when it
// holds another run's results unless `replace`.
std::unique_ptr<sim::FileLock> claim_folder(const std::string& dir, bool replace, const py::handle& shown) {
  namespace fs = std::filesystem;
  std::error_code ec;
  if (fs::exists(dir, ec) && !fs::is_directory(dir, ec))
    raise(PyExc_NotADirectoryError, fmt::format("out = {}: exists and is not a folder", text_of(shown)));
  fs::create_directories(dir, ec);
  if (ec) raise(PyExc_OSError, fmt::format("out = {}: cannot create the folder: {}", text_of(shown), ec.message()));
  auto lock = std::make_unique<sim::FileLock>((fs::path(dir) / "lock").string(),
                                              fmt::format("another swarmtune run is writing into {}", dir));
  std::string found;
  for (const char* file : {"best.json", "evaluations.csv"})
    if (fs::exists(fs::path(dir) / file, ec)) found += (found.empty() ? "" : ", ") + std::string(file);
  if (!found.empty() && !replace)
    raise(PyExc_FileExistsError, fmt::format("out = {}: already holds a run's results ({}); pass replace=True to "
                                             "overwrite them, or choose another folder",
                                             text_of(shown), found));
  return lock;
}

// What fn is called, for best.json: module.qualname, else its repr.
std::string callable_name(const py::handle& fn) {
  if (py::hasattr(fn, "__qualname__")) {
    const py::object qualname = fn.attr("__qualname__");
    const py::object module = py::getattr(fn, "__module__", py::none());
    if (PyUnicode_Check(qualname.ptr()))
      return (PyUnicode_Check(module.ptr()) ? utf8_of(module) + "." : std::string()) + utf8_of(qualname);
  }
  return text_of(fn);
}

// A finished or ongoing search's record in the user's values: its log (fitness = fn's value), the
// best entry, and the settings best.json carries.
struct Record {
  std::vector<ga::LogEntry> log;
  std::optional<std::size_t> best;
  std::vector<std::string> stops;
  std::optional<long long> budget;
  std::string interface;  // "optimize" or "AskTell"
  std::string callable;   // fn's name, for optimize
  double wall_seconds = 0.0;
};

// The point a log entry evaluated, from its values as evaluated (decoding its genes could move a
// log-scaled value by an ulp from what fn was given).
fitness::Candidate point_of(const ga::LogEntry& entry, const ga::GaConfig& space) {
  fitness::Candidate c;
  for (std::size_t i = 0; i < space.declared.size() && i < entry.values.size(); ++i) {
    const ga::Parameter& p = space.declared[i];
    c.extra.push_back(
        {p.name, entry.values[i], p.type == ga::ParameterType::categorical ? p.text(entry.values[i]) : std::string()});
  }
  return c;
}

// The user's best: the highest value, or the lowest when minimising (first of equals).
std::optional<std::size_t> best_of(std::span<const ga::LogEntry> log, Direction d) {
  std::optional<std::size_t> best;
  for (std::size_t i = 0; i < log.size(); ++i)
    if (log[i].valid && (!best || ga::oriented(log[i].fitness, d) > ga::oriented(log[*best].fitness, d))) best = i;
  return best;
}

// The run folder `swarmtune refine` writes for a program (evaluations.csv, best.json), which
// `swarmtune report` draws: engine "python", the space's text and the direction recorded.
void write_folder(const std::string& dir, const Search& s, const Record& r) {
  const ga::LogEntry& best = r.log.at(*r.best);
  const fitness::Candidate best_candidate = point_of(best, s.space);
  nlohmann::json objective = {{"interface", r.interface}, {"space", s.space_toml}};
  if (!r.callable.empty()) objective["callable"] = r.callable;
  nlohmann::json out = {{"algorithm", s.optimiser.name},
                        {"training_fitness", best.fitness},
                        {"fitness", best.fitness},
                        {"direction", to_string(s.direction)},
                        {"evaluations", r.log.size()},
                        {"simulations", r.log.empty() ? 0 : r.log.back().cumulative},
                        {"budget", r.budget ? nlohmann::json(*r.budget) : nlohmann::json(nullptr)},
                        {"seed", s.seed},
                        {"engine", kPythonEngine},
                        {"start", ga::point_json(s.start, s.space)},
                        {"stops", r.stops},
                        {"wall_s", r.wall_seconds},
                        {"objective", objective}};
  out.update(ga::point_json(best_candidate, s.space));
  sim::write_file_atomic(dir + "/evaluations.csv", ga::evaluations_csv(r.log, s.space, ga::Direction::maximize));
  sim::write_file_atomic(dir + "/best.json", out.dump(2) + "\n");
}

// What optimize returns and AskTell.best holds: the best point and fn's value there.
py::dict best_dict(const Search& s, const Record& r) {
  const ga::LogEntry& best = r.log.at(*r.best);
  return py::dict(py::arg("params") = params_dict(point_of(best, s.space), s.space), py::arg("value") = best.fitness);
}

py::dict optimize(const py::handle& fn, const py::handle& space, const py::handle& optimizer,
                  const py::handle& budget_arg, const py::handle& seed, const py::handle& direction,
                  const py::handle& out_arg, const py::handle& replace_arg, const py::handle& population) {
  if (!PyCallable_Check(fn.ptr()))
    raise(PyExc_TypeError, fmt::format("fn = {}: must be a callable taking the parameters (a dict) and returning "
                                       "a number",
                                       typed_text_of(fn)));
  const Search s = search_of(space, optimizer, seed, direction, population);
  const long long budget = to_int(budget_arg, "budget", 1, kMaxBudget, "evaluations: calls of fn");
  const bool replace = to_bool(replace_arg, "replace");
  std::optional<std::string> out;
  if (!out_arg.is_none()) out = to_folder(out_arg, "out");
  std::unique_ptr<sim::FileLock> lock;
  if (out) lock = claim_folder(*out, replace, out_arg);  // refused now, not after the run

  const ga::Objective objective = [&](std::span<const fitness::Candidate> candidates, std::uint64_t) {
    std::vector<fitness::Evaluation> scored;
    scored.reserve(candidates.size());
    for (const fitness::Candidate& c : candidates) {
      if (PyErr_CheckSignals() != 0) throw py::error_already_set();  // Ctrl-C between calls
      const py::dict params = params_dict(c, s.space);
      const py::object returned = py::reinterpret_borrow<py::object>(fn)(params);  // fn's exception propagates
      const double v = value_of(returned, [&] { return fmt::format("fn({})", text_of(params)); });
      scored.push_back(evaluation_of(c, v, s.direction));
    }
    return scored;
  };
  const auto started = std::chrono::steady_clock::now();
  const ga::OptimiserRun run = s.optimiser.run(objective, request_of(s, budget));
  Record r;
  r.log = run.log;
  for (ga::LogEntry& e : r.log) e.fitness = ga::oriented(e.fitness, s.direction);  // fn's own values (exact)
  r.best = best_of(r.log, s.direction);
  r.stops = run.stops;
  r.budget = budget;
  r.interface = "optimize";
  r.callable = callable_name(fn);
  r.wall_seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - started).count();
  if (!r.best) throw std::runtime_error(fmt::format("{}: no evaluation within the budget", s.optimiser.name));
  if (out) write_folder(*out, s, r);
  py::list values;
  for (const ga::LogEntry& e : r.log) values.append(e.fitness);
  py::dict result = best_dict(s, r);
  result["evaluations"] = r.log.size();
  result["optimizer"] = s.optimiser.name;
  result["direction"] = std::string(to_string(s.direction));
  result["seed"] = s.seed;
  result["budget"] = budget;
  result["stops"] = r.stops;
  result["values"] = values;
  result["wall_s"] = r.wall_seconds;
  result["out"] = out_arg;
  return result;
}

// swarmtune.AskTell: ga::AskTell behind Python's objects. The points handed out are kept as the
// dicts given, so that tell(p, value) finds its point by identity (or, for a copy, equality).
class AskTellObject {
 public:
  AskTellObject(const py::handle& space, const py::handle& optimizer, const py::handle& seed,
                const py::handle& direction, const py::handle& budget, const py::handle& population)
      : search_(search_of(space, optimizer, seed, direction, population)) {
    if (!budget.is_none()) record_.budget = to_int(budget, "budget", 1, kMaxBudget, "evaluations: points told");
    record_.interface = "AskTell";
    core_ = std::make_unique<ga::AskTell>(search_.optimiser, request_of(search_, record_.budget.value_or(kUnlimited)));
  }

  py::object ask() {
    std::optional<ga::AskTell::Asked> asked;
    {
      py::gil_scoped_release release;  // the optimiser's thread needs no GIL; a waiting ask holds none
      asked = core_->ask();
    }
    if (!asked) {
      if (const ga::OptimiserRun* run = core_->run()) record_.stops = run->stops;
      return py::none();
    }
    py::dict params = params_dict(asked->candidate, search_.space);
    pending_.push_back({asked->ticket, params, std::move(asked->candidate), asked->round});
    return params;
  }

  void tell(const py::handle& params, const py::handle& value) {
    if (!PyDict_Check(params.ptr()))
      raise(PyExc_TypeError, fmt::format("params = {}: must be the dict ask() returned", typed_text_of(params)));
    auto it = std::find_if(pending_.begin(), pending_.end(), [&](const Pending& p) { return p.params.is(params); });
    if (it == pending_.end())
      it = std::find_if(pending_.begin(), pending_.end(), [&](const Pending& p) {
        const int equal = PyObject_RichCompareBool(p.params.ptr(), params.ptr(), Py_EQ);
        if (equal < 0) throw py::error_already_set();
        return equal == 1;
      });
    if (it == pending_.end())
      raise(PyExc_ValueError, fmt::format("params = {}: not a point ask() returned and not yet told ({} outstanding)",
                                          text_of(params), pending_.size()));
    const double v = value_of(value, [] { return std::string("value"); });
    core_->tell(it->ticket, evaluation_of(it->candidate, v, search_.direction));
    ga::LogEntry e;
    e.phase = search_.optimiser.name;
    e.round = it->round;
    e.genes = ga::encode(it->candidate, search_.space).genes;
    e.values = ga::point_values(it->candidate, search_.space);
    e.fitness = v;
    e.simulations = 1;
    e.cumulative = static_cast<long>(record_.log.size()) + 1;
    record_.log.push_back(std::move(e));
    const std::size_t last = record_.log.size() - 1;
    if (!record_.best ||
        ga::oriented(v, search_.direction) > ga::oriented(record_.log[*record_.best].fitness, search_.direction))
      record_.best = last;
    pending_.erase(it);
  }

  py::object best() const { return record_.best ? py::object(best_dict(search_, record_)) : py::object(py::none()); }
  std::size_t evaluations() const { return record_.log.size(); }
  py::list outstanding() const {
    py::list out;
    for (const Pending& p : pending_) out.append(p.params);
    return out;
  }

  void write(const py::handle& out_arg, const py::handle& replace_arg) {
    const std::string dir = to_folder(out_arg, "out");
    const bool replace = to_bool(replace_arg, "replace");
    if (!record_.best) raise(PyExc_ValueError, fmt::format("out = {}: nothing told yet to write", text_of(out_arg)));
    // The folder this object wrote last may be written again (a checkpoint), without replace.
    const auto lock = claim_folder(dir, replace || dir == written_, out_arg);
    record_.wall_seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - created_).count();
    write_folder(dir, search_, record_);
    written_ = dir;
  }

 private:
  struct Pending {
    std::size_t ticket = 0;
    py::dict params;
    fitness::Candidate candidate;
    std::uint64_t round = 0;
  };
  Search search_;
  Record record_;
  std::unique_ptr<ga::AskTell> core_;
  std::vector<Pending> pending_;  // asked, not told, in the order asked
  std::string written_;
  std::chrono::steady_clock::time_point created_ = std::chrono::steady_clock::now();  // best.json's wall_s
};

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
  m.def(
      "optimize",
      [](const sp::Callable& fn, const sp::Space& space, const sp::Str& optimizer, const sp::Int& budget,
         const sp::Int& seed, const sp::Str& direction, const sp::OptionalPath& out, const sp::Bool& replace,
         const sp::OptionalInt& population) {
        return sp::optimize(fn.object, space.object, optimizer.object, budget.object, seed.object, direction.object,
                            out.object, replace.object, population.object);
      },
      py::arg("fn"), py::arg("space"), py::kw_only(), py::arg("optimizer") = "ga", py::arg("budget") = 1000,
      py::arg("seed") = 1, py::arg("direction") = "maximize", py::arg("out") = py::none(), py::arg("replace") = false,
      py::arg("population") = py::none(),
      "Tunes fn's parameters with one of swarmtune's optimisers, calling fn(params) for each candidate.\n\n"
      "fn (Callable[[dict], float]): takes {name: value} with exactly the space's parameters (a real as float, an "
      "integer as int, a categorical as its choice, a str) and returns a finite number (int, float or numpy's).\n"
      "space (dict | str | os.PathLike): {name: (low, high)} for a real, or {name: {'type': 'real' | 'integer' | "
      "'log' | 'categorical', 'low': float, 'high': float, 'choices': [str, ...], 'default': value}} ('log': a "
      "real searched on a log scale, low > 0); or the path of a space file ([[parameters]], docs/parameters.md).\n"
      "optimizer (str): 'ga' (the paper's GA), 'cmaes', 'xnes' (pagmo2), an NLopt name ('LN_SBPLX', ...), "
      "'optuna-tpe', 'optuna-cmaes' or 'ga+NAME'; irace is refused (it races over seeded trials).\n"
      "budget (int): evaluations, each one call of fn (the GA calls fn once per distinct genotype of a "
      "generation).\n"
      "seed (int): all of the optimiser's randomness; the same seed (and fn) gives the same result.\n"
      "direction (str): 'maximize' or 'minimize' fn.\n"
      "out (str | os.PathLike | None): a run folder to write at the end (evaluations.csv, best.json; "
      "`swarmtune report OUT` draws it), refused if it holds a run's results unless replace (bool) is True.\n"
      "population (int | None): the GA's genotypes per generation (default 64, or a space file's [ga]), or "
      "cmaes/xnes's λ.\n\n"
      "Returns a dict: params (the best point), value (fn's value there), evaluations, values (fn's value at "
      "each evaluation, in order), optimizer, direction, seed, budget, stops (why the optimiser stopped), wall_s, "
      "out. An exception raised by fn stops the run and propagates as it is; a return that is not a finite "
      "number is a TypeError or ValueError naming it.");

  py::class_<sp::AskTellObject>(
      m, "AskTell",
      "An optimiser driven from outside: p = opt.ask() gives a point (a dict, as optimize's fn gets it, or None "
      "once the run is over: its budget spent or the optimiser stopped), opt.tell(p, value) gives fn's value "
      "there. Any optimiser optimize takes: it runs on a thread of its own that waits for the told values (a GA "
      "generation is asked whole, then bred from all of it; NLopt and pagmo2 ask one point at a time). The "
      "same seed and the same values give the same points, and those optimize gives for that fn (with the "
      "same budget).")
      .def(py::init([](const sp::Space& space, const sp::Str& optimizer, const sp::Int& seed, const sp::Str& direction,
                       const sp::OptionalInt& budget, const sp::OptionalInt& population) {
             return std::make_unique<sp::AskTellObject>(space.object, optimizer.object, seed.object, direction.object,
                                                        budget.object, population.object);
           }),
           py::arg("space"), py::kw_only(), py::arg("optimizer") = "ga", py::arg("seed") = 1,
           py::arg("direction") = "maximize", py::arg("budget") = py::none(), py::arg("population") = py::none(),
           "space, optimizer, seed, direction and population as optimize's; budget (int | None): the points "
           "it asks for at most (None: no limit).")
      .def(
          "ask", [](sp::AskTellObject& o) { return sp::OptionalDict{o.ask()}; },
          "The next point (dict), or None once the run is over. Raises RuntimeError when every point of the "
          "optimiser's current batch is asked and some are not told: it cannot go on without them.")
      .def(
          "tell",
          [](sp::AskTellObject& o, const sp::Dict& params, const sp::Float& value) {
            o.tell(params.object, value.object);
          },
          py::arg("params"), py::arg("value"),
          "fn's value (a finite number) at params, a point ask() returned (that dict, or one equal to it).")
      .def_property_readonly(
          "best", [](const sp::AskTellObject& o) { return sp::OptionalDict{o.best()}; },
          "{'params': dict, 'value': float}, the best point told so far in the direction, or None.")
      .def_property_readonly("evaluations", &sp::AskTellObject::evaluations, "How many values have been told.")
      .def_property_readonly("outstanding", &sp::AskTellObject::outstanding,
                             "The points asked and not yet told (list of dict).")
      .def(
          "write",
          [](sp::AskTellObject& o, const sp::Path& out, const sp::Bool& replace) {
            o.write(out.object, replace.object);
          },
          py::arg("out"), py::kw_only(), py::arg("replace") = false,
          "Writes the run folder of what has been told (evaluations.csv, best.json; `swarmtune report OUT` draws "
          "it); refused if OUT holds a run's results unless replace is True or this object wrote them.");
}
