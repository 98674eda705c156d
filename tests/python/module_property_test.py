#!/usr/bin/python3
"""Property test of the Python module's edge: every public function of `swarmtune`,
every argument position (and the places inside one: a params entry, a list's element, a box's
bound), each of 475 generated Python values: None, bools, ints up to 10**5000, floats with
NaN and ±inf, strings (a lone surrogate, a NUL), bytes, complex, Fraction, Decimal, paths, objects
whose repr raises, nested lists, tuples, dicts, numpy scalars of every dtype and numpy arrays of
every dtype in shapes (), (0,), (1,), (2,), (3,), (2, 2), (0, 3), (1, 1) (object arrays holding
any of the above). Each call either returns (a statistic: no NaN; start_point: a finite point, its
box being finite) or raises TypeError, ValueError or OverflowError (a path argument: also OSError)
whose message names the argument. Warnings are errors.

The cases run in a child process that prints each case before running it: a crash (SIGSEGV,
an abort) fails this test and names the case, instead of killing the test run silently. Values
come from random.Random(40) and numpy.random.default_rng(40); the same cases every run.

Run by ctest with PYTHONPATH set to the module's folder; `module_property_test.py --child` runs
the cases in this process.
"""
import decimal
import fractions
import math
import os
import pathlib
import random
import subprocess
import sys
import tempfile
import time

HERE = os.path.dirname(os.path.abspath(__file__))
PROTOCOL = os.path.join(HERE, "..", "support", "small_protocol.toml")
ALLOWED = (TypeError, ValueError, OverflowError)


class BadRepr:
    """An object whose repr raises: the module must still say which argument it was."""

    def __repr__(self):
        raise RuntimeError("no repr")


class Floaty:
    """Not a number, though it has __float__ and __index__ that raise."""

    def __float__(self):
        raise RuntimeError("no float")

    def __index__(self):
        raise RuntimeError("no index")


def generated_values():
    import numpy as np

    rng = random.Random(40)
    nprng = np.random.default_rng(40)
    ints = [0, 1, -1, 2, 3, 7, 12, 2**31, 2**53 + 1, 2**63 - 1, 2**63, 2**64 - 1, 2**64, -2**63 - 1,
            10**400, -10**400, 10**5000]
    floats = [0.0, -0.0, 0.5, 1.0, 2.5, -1.0, 1e-300, 5e-324, 1e300, sys.float_info.max, -sys.float_info.max,
              math.nan, math.inf, -math.inf]
    texts = ["", "0.5", "1", "abc", "\ud800", "a\x00b", "robot", "model", "trial", "held_out", "[scenario]\n",
             'name = "x"\n[[variants]]\nname = "v"\ntrials = 1\n[[variants.resources]]\nradius = 0.25\n'
             'target = true\n']
    others = [None, True, False, b"1", bytearray(b"1"), complex(1, 0), complex(0.5, 2), fractions.Fraction(1, 3),
              decimal.Decimal("0.5"), decimal.Decimal("nan"), object(), BadRepr(), Floaty(),
              pathlib.Path("/nonexistent/x.toml"), pathlib.Path(PROTOCOL), PROTOCOL, "/", "/dev/null",
              [], (), {}, set(), range(3), {"theta": 0.5}, {"theta": 0.5, "rho": 600.0}, {1: 2},
              [0.5, 0.25], (0.0, 1.0), [(0.0, 1.0)], [[0.0, 1.0], [2.0, 3.0]], [math.inf, -math.inf],
              [-math.inf, math.inf, 0.0], [0.5, math.nan], [[]], [None], ["1"], [True], [10**400]]
    values = ints + floats + texts + others

    # numpy scalars of every dtype, and arrays of every dtype and shape.
    dtypes = ["?", "b", "h", "i", "l", "q", "B", "H", "I", "L", "Q", "e", "f", "d", "g", "F", "D", "G",
              "S3", "U3", "V4", "O", "M8[s]", "m8[s]"]
    samples = {"?": [True, False], "e": [0.5, -1.0, math.nan, math.inf, 70000.0], "S3": [b"1", b"ab"],
               "U3": ["0.5", "x"], "V4": [b"\0\0\0\0"], "O": [0.5, None, "x", [1.0]], "M8[s]": [1], "m8[s]": [3]}
    for code in dtypes:
        dtype = np.dtype(code)
        if code in samples:
            pool = samples[code]
        elif dtype.kind in "iu":
            pool = [0, 1, 3, 7] + ([-1] if dtype.kind == "i" else [])
        elif dtype.kind == "f":
            pool = [0.0, 0.5, -1.0, math.nan, math.inf, -math.inf, 1e30]
        else:  # complex
            pool = [0j, 0.5 + 0j, 1 + 2j]
        with np.errstate(all="ignore"):
            for v in pool:
                if code == "O":
                    values.append(np.array(v if not isinstance(v, list) else None, dtype=object)[()])
                elif code.startswith("M8"):
                    values.append(np.datetime64(v, "s"))
                elif code.startswith("m8"):
                    values.append(np.timedelta64(v, "s"))
                else:
                    values.append(np.array(v).astype(dtype)[()])
            for shape in [(), (0,), (1,), (2,), (3,), (2, 2), (0, 3), (1, 1)]:
                size = int(np.prod(shape))
                picks = [pool[int(k)] for k in nprng.integers(0, len(pool), size)]
                if code == "O":
                    a = np.empty(shape, dtype=object)
                    for k, index in enumerate(np.ndindex(*shape)):
                        a[index] = picks[k]
                elif code.startswith("M8") or code.startswith("m8"):
                    a = np.array(picks, dtype="int64").reshape(shape).astype(dtype)
                else:
                    a = np.array(picks, dtype=object).reshape(shape).astype(dtype) if size else np.zeros(shape, dtype)
                values.append(a)
    values += [np.uint64(2**64 - 1), np.int64(-2**63), np.float64(1e300), np.longdouble("1e4000"),
               np.array(1.0), np.array(600), np.array([[0.0, 1.0]]), np.zeros((2, 2)), np.array([])]

    # Nested lists and tuples of what came before (a list holding an array among them).
    flat = list(values)
    def nested(depth):
        if depth == 0 or rng.random() < 0.4:
            return rng.choice(flat)
        items = [nested(depth - 1) for _ in range(rng.randrange(0, 4))]
        return items if rng.random() < 0.7 else tuple(items)
    values += [nested(3) for _ in range(80)]
    values += [[rng.choice(floats) for _ in range(rng.randrange(1, 6))] for _ in range(20)]
    return values


def positions():
    """(function, argument name as the message must spell it, whether it is a path, call(v))."""
    import swarmtune

    fast = dict(protocol=PROTOCOL, trials=1, seed=1, threads=1, engine="model")
    ok = {"theta": 0.5, "rho": 600.0}
    out = []
    for f in (swarmtune.evaluate, swarmtune.evaluate_json):
        name = f.__name__
        out.append((name, "params", False, lambda v, f=f: f(v, **fast)))
        for key, needle in (("theta", "params['theta']"), ("rho", "params['rho']"),
                            ("log10_rho", "params['log10_rho']"), ("count_range", "count_range"),
                            ("mean_run_duration", "mean_run_duration"), ("count_walls", "count_walls")):
            def call(v, f=f, key=key):
                params = {"theta": 0.5, "rho": 600.0}
                if key == "log10_rho":
                    del params["rho"]
                params[key] = v
                return f(params, **fast)
            out.append((name, needle, False, call))
        for arg in ("trials", "seed", "threads", "protocol", "protocol_toml", "engine", "round", "stream"):
            def call(v, f=f, arg=arg):
                kwargs = dict(fast)
                if arg == "protocol_toml":
                    kwargs["protocol"] = None
                kwargs[arg] = v
                return f(ok, **kwargs)
            out.append((name, arg, arg == "protocol", call))

    short = dict(seed=1, robots=2, duration=5.0)
    s = swarmtune.simulate
    out.append(("simulate", "params", False, lambda v: s(v, **short)))
    for key, needle in (("theta", "params['theta']"), ("rho", "params['rho']"), ("log10_rho", "params['log10_rho']"),
                        ("count_range", "count_range"), ("count_walls", "count_walls")):
        out.append(("simulate", needle, False, lambda v, key=key: s({key: v}, **short)))
    for arg in ("scenario", "seed", "robots", "duration"):
        out.append(("simulate", arg, arg == "scenario", lambda v, arg=arg: s(ok, **{**short, arg: v})))

    p = swarmtune.protocol_info
    out.append(("protocol_info", "protocol", True, lambda v: p(v, trials=1)))
    out.append(("protocol_info", "protocol_toml", False, lambda v: p(protocol_toml=v)))
    out.append(("protocol_info", "trials", False, lambda v: p(PROTOCOL, trials=v)))

    out.append(("repeat_seeds", "seed", False, lambda v: swarmtune.repeat_seeds(v, 0)))
    out.append(("repeat_seeds", "repeat", False, lambda v: swarmtune.repeat_seeds(1, v)))

    sp = swarmtune.start_point
    out.append(("start_point", "seed", False, lambda v: sp(v, 0, [(0.0, 1.0)])))
    out.append(("start_point", "repeat", False, lambda v: sp(1, v, [(0.0, 1.0)])))
    out.append(("start_point", "box", False, lambda v: sp(1, 0, v)))
    out.append(("start_point", "box", False, lambda v: sp(1, 0, [(0.0, 1.0), v])))
    out.append(("start_point", "box", False, lambda v: sp(1, 0, [(v, 1.0)])))
    out.append(("start_point", "box", False, lambda v: sp(1, 0, [(0.0, v)])))

    q = swarmtune.quantile
    out.append(("quantile", "values", False, lambda v: q(v, 0.5)))
    out.append(("quantile", "values", False, lambda v: q([1.0, v], 0.5)))
    out.append(("quantile", "q", False, lambda v: q([1.0, 2.0], v)))
    w = swarmtune.wilcoxon
    out.append(("wilcoxon", "a", False, lambda v: w(v, [0.0, 0.0])))
    out.append(("wilcoxon", "b", False, lambda v: w([1.0, 2.0], v)))
    out.append(("wilcoxon", "a", False, lambda v: w([1.0, v], [0.0, 0.0])))
    out.append(("wilcoxon", "b", False, lambda v: w([1.0, 2.0], [0.0, v])))
    out.append(("holm", "p", False, lambda v: swarmtune.holm(v)))
    out.append(("holm", "p", False, lambda v: swarmtune.holm([0.5, v])))
    out += optimiser_positions(swarmtune)
    return out


class Enough(Exception):
    """What the objective of a long run raises after a few calls: a budget that is accepted."""


def in_scratch(call):
    """call(v) with a scratch folder as the working directory, so that a relative run folder
    (out = 'abc') is made there; an existing absolute folder ('/') is not written into."""
    def scratch(v):
        if isinstance(v, (str, pathlib.Path)) and os.path.isabs(v) and os.path.isdir(v):
            return None
        with tempfile.TemporaryDirectory() as folder:
            here = os.getcwd()
            os.chdir(folder)
            try:
                return call(v)
            finally:
                os.chdir(here)
    return scratch


def optimiser_positions(swarmtune):
    """optimize's and AskTell's arguments, the places inside a space entry, fn's return value and
    what tell() is given. A run is short (a budget of 3; a larger budget accepted is stopped by
    its objective after 20 calls)."""
    space = {"x": (0.0, 1.0)}
    o = swarmtune.optimize

    def calls(n=20):
        count = [0]
        def fn(params):
            count[0] += 1
            if count[0] > n:
                raise Enough
            return 0.5
        return fn

    def stopped(call):
        def run(v):
            try:
                return call(v)
            except Enough:
                return None
        return run

    out = [("optimize", "fn", False, lambda v: o(v, space, budget=3)),
           ("optimize", "fn(", False, lambda v: o(lambda p: v, space, budget=3)),
           ("optimize", "space", True, lambda v: o(calls(), v, budget=3))]
    for needle, make in (("space['x']", lambda v: {"x": v}), ("space['x']", lambda v: {"x": (v, 1.0)}),
                         ("space['x']", lambda v: {"x": (0.0, v)}),
                         ("space['x']", lambda v: {"x": {"type": v, "low": 0.0, "high": 1.0}}),
                         ("space['x']", lambda v: {"x": {"low": v, "high": 1.0}}),
                         ("space['x']", lambda v: {"x": {"type": "integer", "low": 0, "high": v}}),
                         ("space['x']", lambda v: {"x": {"low": 0.0, "high": 1.0, "default": v}}),
                         ("space['x']", lambda v: {"x": {"type": "categorical", "choices": v}}),
                         ("space['x']", lambda v: {"x": {"choices": ["a", v]}}),
                         ("space['x']", lambda v: {"x": {"choices": ["a", "b"], "default": v}})):
        out.append(("optimize", needle, False, stopped(lambda v, make=make: o(calls(), make(v), budget=3))))

    def keyed(v):  # a parameter's name: any hashable value as the space's key
        try:
            entry = {v: (0.0, 1.0)}
        except TypeError:
            return None
        return o(calls(), entry, budget=3)
    out.append(("optimize", "space", False, stopped(keyed)))
    for arg in ("optimizer", "budget", "seed", "direction", "replace", "population"):
        out.append(("optimize", arg, False, stopped(lambda v, arg=arg: o(calls(), space, **{"budget": 3, arg: v}))))
    out.append(("optimize", "out", True, in_scratch(lambda v: o(calls(), space, budget=3, out=v))))

    a = swarmtune.AskTell
    out.append(("AskTell", "space", True, lambda v: a(v).ask()))
    for arg in ("optimizer", "seed", "direction", "budget", "population"):
        out.append(("AskTell", arg, False, lambda v, arg=arg: a(space, **{arg: v}).ask()))

    def tell(v, position):
        opt = a(space, budget=3)
        p = opt.ask()
        return opt.tell(v, 0.5) if position == "params" else opt.tell(p, v)
    out.append(("AskTell", "params", False, lambda v: tell(v, "params")))
    out.append(("AskTell", "value", False, lambda v: tell(v, "value")))

    def write(v, arg):
        opt = a(space, budget=3)
        opt.tell(opt.ask(), 0.5)
        return opt.write(v) if arg == "out" else opt.write("run", replace=v)
    out.append(("AskTell", "out", True, in_scratch(lambda v: write(v, "out"))))
    out.append(("AskTell", "replace", False, in_scratch(lambda v: write(v, "replace"))))
    return out


def has_nan(x):
    if isinstance(x, float):
        return math.isnan(x)
    if isinstance(x, dict):
        return any(has_nan(v) for v in x.values())
    if isinstance(x, (list, tuple)):
        return any(has_nan(v) for v in x)
    return False


def short(v):
    try:
        text = repr(v)
    except Exception:
        text = f"<{type(v).__name__} whose repr raises>"
    text = " ".join(text.split())   # one line: the parent reads the last case from the last line
    return text if len(text) <= 120 else text[:100] + f"... ({len(text)} characters, {type(v).__name__})"


def child():
    import swarmtune

    values = generated_values()
    public = sorted(n for n in dir(swarmtune) if not n.startswith("_") and callable(getattr(swarmtune, n)))
    cases = positions()
    covered = {c[0] for c in cases} | {"gene_bounds"}
    if covered != set(public):
        print(f"FAIL: the cases cover {sorted(covered)}, the module has {public}")
        return 1
    assert swarmtune.gene_bounds()   # no arguments: nothing to vary
    failures, calls, returned = [], 0, 0
    for k, (function, needle, is_path, call) in enumerate(cases):
        for j, v in enumerate(values):
            print(f"case {k}.{j}: {function}, {needle} = {short(v)}", flush=True)
            calls += 1
            try:
                result = call(v)
            except ALLOWED + ((OSError,) if is_path else ()) as e:
                if needle not in str(e):
                    failures.append(f"{function}, {needle} = {short(v)}: {type(e).__name__} not naming "
                                    f"{needle}: {e}")
                continue
            except BaseException as e:  # noqa: B902 - any other exception is the failure looked for
                failures.append(f"{function}, {needle} = {short(v)}: {type(e).__name__}: {e}")
                continue
            returned += 1
            if function in ("quantile", "wilcoxon", "holm", "start_point") and has_nan(result):
                failures.append(f"{function}, {needle} = {short(v)}: a silent NaN: {result!r}")
            if function == "start_point" and not all(math.isfinite(x) for x in result):
                failures.append(f"{function}, {needle} = {short(v)}: a point outside any finite box: {result!r}")
    print(f"done: {calls} calls ({len(cases)} argument positions x {len(values)} values): {returned} returned, "
          f"{calls - returned} raised; {len(failures)} failures", flush=True)
    for f in failures[:40]:
        print("FAIL:", f)
    if len(failures) > 40:
        print(f"... and {len(failures) - 40} more")
    return 1 if failures else 0


def main():
    started = time.monotonic()
    done = subprocess.run([sys.executable, "-W", "error", os.path.abspath(__file__), "--child"],
                          stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True, errors="replace")
    lines = done.stdout.splitlines()
    took = time.monotonic() - started
    if done.returncode < 0:
        last = next((line for line in reversed(lines) if line.startswith("case ")), "(before the first case)")
        print(f"module_property_test: FAIL: the interpreter died of signal {-done.returncode} in {took:.1f} s at "
              f"{last}")
        print("\n".join(lines[-5:]))
        return 1
    report = [line for line in lines if not line.startswith("case ")]
    print("\n".join(report))
    if done.returncode != 0:
        print(f"module_property_test: FAIL (exit {done.returncode}) in {took:.1f} s")
        return 1
    print(f"module_property_test: pass in {took:.1f} s")
    return 0


if __name__ == "__main__":
    sys.exit(child() if sys.argv[1:] == ["--child"] else main())
