#!/usr/bin/python3
"""swarmtune.optimize(fn, space, ...) and swarmtune.AskTell: the optimisers on a Python callable.

A space of two reals x and y, an integer n and a categorical kind (no theta or rho): fn gets exactly
those, n as an int, kind as one of its choices, every value in its range; minimising a convex
function finds its minimum within a stated tolerance with a fixed seed; the same seed gives the same
result, and minimising f is maximising −f step for step; an exception raised by fn propagates as
itself and stops the run; a bad space entry or a bad return is a TypeError or ValueError naming it.
AskTell gives the points optimize evaluates (GA and pagmo2's cmaes), refuses a point it did not
ask for, and says when the optimiser waits for values. A run folder written by optimize (or
AskTell.write) is drawn by `swarmtune report`, its answer and curve equal to the files.

Run by ctest with PYTHONPATH set to the module's folder and SWARMTUNE_BINARY to the binary.
"""
import csv
import gc
import json
import math
import os
import re
import subprocess
import sys
import tempfile
import unittest

import numpy as np

import swarmtune

BINARY = os.environ.get("SWARMTUNE_BINARY")
HERE = os.path.dirname(os.path.abspath(__file__))
SPACE_FILE = os.path.join(HERE, "..", "support", "mixed_space.toml")  # x, y, n, kind: the same space as SPACE
SPACE = {
    "x": (-5.0, 5.0),
    "y": {"type": "real", "low": -3.0, "high": 3.0},
    "n": {"type": "integer", "low": 0, "high": 6},
    "kind": {"type": "categorical", "choices": ["a", "b", "c"]},
}
KIND_COST = {"a": 1.0, "b": 0.0, "c": 2.0}


def bowl(p):
    """Convex in x, y and n, its minimum 0 at x = 1, y = −0.5, n = 3, kind = 'b'."""
    return (p["x"] - 1.0) ** 2 + (p["y"] + 0.5) ** 2 + (p["n"] - 3) ** 2 + KIND_COST[p["kind"]]


class Recorder:
    """fn that keeps every point it is given."""

    def __init__(self, f=bowl):
        self.f, self.points = f, []

    def __call__(self, p):
        self.points.append(dict(p))
        return self.f(p)


class Optimize(unittest.TestCase):
    def test_fn_gets_exactly_its_parameters_typed_and_in_range(self):
        for optimizer in ("ga", "LN_SBPLX", "cmaes", "xnes", "ga+LN_BOBYQA"):
            fn = Recorder()
            result = swarmtune.optimize(fn, SPACE, optimizer=optimizer, budget=120, seed=3)
            self.assertEqual(len(fn.points), result["evaluations"], optimizer)
            self.assertLessEqual(result["evaluations"], 120)
            for p in fn.points:
                self.assertEqual(list(p), ["x", "y", "n", "kind"], optimizer)   # the space's order, nothing else
                self.assertIs(type(p["x"]), float)
                self.assertIs(type(p["y"]), float)
                self.assertIs(type(p["n"]), int)
                self.assertIs(type(p["kind"]), str)
                self.assertTrue(-5.0 <= p["x"] <= 5.0 and -3.0 <= p["y"] <= 3.0, p)
                self.assertIn(p["n"], range(0, 7))
                self.assertIn(p["kind"], ("a", "b", "c"))
            self.assertEqual(result["values"], [bowl(p) for p in fn.points])
            self.assertEqual(result["optimizer"], optimizer)
        self.assertEqual(set(result), {"params", "value", "evaluations", "values", "optimizer", "direction", "seed",
                                       "budget", "stops", "wall_s", "out"})

    def test_minimize_finds_the_minimum_of_a_convex_function(self):
        # Tolerance: within 0.05 of the minimum 0 with seed 1 and 4000 evaluations (the GA), and the
        # discrete parameters exactly at theirs.
        result = swarmtune.optimize(bowl, SPACE, budget=4000, seed=1, direction="minimize")
        self.assertEqual(result["direction"], "minimize")
        self.assertLess(result["value"], 0.05, result)
        self.assertEqual(result["value"], min(result["values"]))
        self.assertEqual(result["value"], bowl(result["params"]))
        self.assertEqual((result["params"]["n"], result["params"]["kind"]), (3, "b"))
        self.assertAlmostEqual(result["params"]["x"], 1.0, delta=0.2)
        self.assertAlmostEqual(result["params"]["y"], -0.5, delta=0.2)
        # A local method from the space's middle, on the reals alone.
        local = swarmtune.optimize(lambda p: (p["x"] - 1.0) ** 2 + (p["y"] + 0.5) ** 2,
                                   {"x": (-5.0, 5.0), "y": (-3.0, 3.0)}, optimizer="LN_SBPLX", budget=300,
                                   direction="minimize")
        self.assertLess(local["value"], 1e-6, local)

    def test_same_seed_same_result_and_minimize_is_maximize_of_the_negation(self):
        a = swarmtune.optimize(bowl, SPACE, budget=500, seed=7, direction="minimize")
        b = swarmtune.optimize(bowl, SPACE, budget=500, seed=7, direction="minimize")
        del a["wall_s"], b["wall_s"]
        self.assertEqual(a, b)
        other = swarmtune.optimize(bowl, SPACE, budget=500, seed=8, direction="minimize")
        self.assertNotEqual(a["values"], other["values"])
        up = swarmtune.optimize(lambda p: -bowl(p), SPACE, budget=500, seed=7)   # maximize, the default
        self.assertEqual(up["direction"], "maximize")
        self.assertEqual(up["params"], a["params"])
        self.assertEqual(up["values"], [-v for v in a["values"]])
        self.assertEqual(up["value"], -a["value"])

    def test_a_space_file_is_the_same_space(self):
        a = swarmtune.optimize(bowl, SPACE_FILE, budget=200, seed=2, direction="minimize")
        self.assertEqual(list(a["params"]), ["x", "y", "n", "kind"])
        self.assertIn(a["params"]["kind"], ("a", "b", "c"))

    def test_a_log_scaled_value_is_exactly_what_fn_was_given(self):
        space = {"lr": {"type": "log", "low": 1e-5, "high": 1.0}, "x": (0.0, 1.0)}
        f = lambda p: -(math.log10(p["lr"]) + 2.0) ** 2 - p["x"]   # noqa: E731
        for optimizer in ("ga", "LN_SBPLX", "xnes"):
            result = swarmtune.optimize(f, space, optimizer=optimizer, budget=300)
            self.assertEqual(result["value"], f(result["params"]), optimizer)
            self.assertTrue(1e-5 <= result["params"]["lr"] <= 1.0)
            self.assertAlmostEqual(math.log10(result["params"]["lr"]), -2.0, delta=0.3)

    def test_numpy_numbers_and_ints_are_values(self):
        for convert in (np.float64, np.float32, np.array, int, np.int64):
            result = swarmtune.optimize(lambda p, c=convert: c(round(p["x"])), {"x": (0.0, 3.0)}, budget=30)
            self.assertEqual(result["value"], 3.0, convert)

    def test_an_exception_from_fn_propagates_and_stops_the_run(self):
        class Stop(Exception):
            pass

        calls = []

        def fn(p):
            calls.append(p)
            if len(calls) == 5:
                raise Stop("enough")
            return p["x"]

        for optimizer in ("ga", "LN_SBPLX", "cmaes"):
            calls.clear()
            with self.assertRaises(Stop) as raised:
                swarmtune.optimize(fn, SPACE, optimizer=optimizer, budget=1000)
            self.assertEqual(str(raised.exception), "enough")
            self.assertEqual(len(calls), 5, optimizer)   # nothing more was called
        with self.assertRaises(KeyError):
            swarmtune.optimize(lambda p: p["theta"], SPACE, budget=10)   # no theta in this space

    def test_a_bad_return_is_named(self):
        cases = [("abc", TypeError, ["fn({'x':", "'abc' (str)", "number"]),
                 (None, TypeError, ["fn(", "None"]),
                 (True, TypeError, ["fn(", "bool"]),
                 (float("nan"), ValueError, ["fn(", "nan", "finite"]),
                 (float("inf"), ValueError, ["fn(", "finite"]),
                 (np.array([1.0, 2.0]), TypeError, ["fn(", "shape (2,)"]),
                 ([1.0], TypeError, ["fn(", "[1.0]"])]
        for returned, error, needles in cases:
            with self.assertRaises(error) as raised:
                swarmtune.optimize(lambda p, r=returned: r, {"x": (0.0, 1.0)}, budget=10)
            for needle in needles:
                self.assertIn(needle, str(raised.exception), returned)

    def test_bad_space_entries_are_named(self):
        cases = [
            ([("x", 0, 1)], TypeError, ["space = [('x', 0, 1)]", "dict"]),
            ({"x": "wide"}, TypeError, ["space['x'] = 'wide' (str)", "(low, high)"]),
            ({"x": (0.0, "1")}, TypeError, ["space['x']['high'] = '1' (str)"]),
            ({"x": (0.0, 1.0, 2.0)}, ValueError, ["space['x']", "not 3"]),
            ({"x": (1.0, 0.0)}, ValueError, ["space['x']", "low < high"]),
            ({"x": (0.0, math.inf)}, ValueError, ["space['x']['high'] = inf", "finite"]),
            ({1: (0.0, 1.0)}, TypeError, ["space: key 1 (int)", "str"]),
            ({"x": {"type": "integer", "low": 0}}, ValueError, ["space['x']", "'low' and 'high'"]),
            ({"x": {"type": "int", "low": 0, "high": 3}}, ValueError, ["space['x']['type'] = 'int'", "'integer'"]),
            ({"x": {"type": 3}}, TypeError, ["space['x']['type'] = 3 (int)"]),
            ({"x": {"lo": 0, "hi": 1}}, ValueError, ["space['x']: unknown key 'lo'", "low, high"]),
            ({"x": {"type": "log", "low": 0.0, "high": 10.0}}, ValueError, ["space['x'].range", "log scale needs lo > 0"]),
            ({"x": {"type": "integer", "low": 0.2, "high": 0.8}}, ValueError, ["space['x'].range", "whole number"]),
            ({"x": {"low": 0.0, "high": 1.0, "default": 2.0}}, ValueError, ["space['x'].default = 2", "range"]),
            ({"k": {"choices": ["a", 1]}}, TypeError, ["space['k']['choices'][1] = 1 (int)", "str"]),
            ({"k": {"choices": "ab"}}, TypeError, ["space['k']['choices'] = 'ab' (str)"]),
            ({"k": {"choices": ["a", "a"]}}, ValueError, ["space['k'].choices[1]", "each choice once"]),
            ({"k": {"choices": ["a b"]}}, ValueError, ["space['k']['choices'][0] = 'a b'", "no blanks"]),
            ({"k": {"choices": ["a"], "default": "z"}}, ValueError, ["space['k']['default'] = 'z'", "one of the choices"]),
            ({"k": {"type": "categorical"}}, ValueError, ["space['k']", "needs 'choices'"]),
            ({"k": {"choices": ["a"], "low": 0}}, ValueError, ["space['k']", "not 'low' and 'high'"]),
            ({"seed": (0.0, 1.0)}, ValueError, ["space['seed'].name", "not seed"]),
            ({"x y": (0.0, 1.0)}, ValueError, ["space['x y'].name"]),
            ({}, ValueError, ["space = {}", "no parameter"]),
            ("/nonexistent/space.toml", FileNotFoundError, ["space = '/nonexistent/space.toml'", "no such file"]),
        ]
        for space, error, needles in cases:
            with self.assertRaises(error, msg=repr(space)) as raised:
                swarmtune.optimize(bowl, space, budget=10)
            for needle in needles:
                self.assertIn(needle, str(raised.exception), repr(space))
        with tempfile.NamedTemporaryFile("w", suffix=".toml") as f:
            f.write('[[parameter]]\nname = "x"\nrange = [0.0, 1.0]\n')
            f.flush()
            with self.assertRaises(ValueError) as raised:
                swarmtune.optimize(bowl, f.name, budget=10)
            self.assertIn("did you mean 'parameters'", str(raised.exception))

    def test_bad_arguments_are_named(self):
        cases = [(dict(optimizer="annealing"), ValueError, ["optimizer = 'annealing'", "LN_SBPLX", "cmaes"]),
                 (dict(optimizer="irace"), ValueError, ["optimizer = 'irace'", "instances"]),
                 (dict(direction="down"), ValueError, ["direction = 'down'", "'minimize'"]),
                 (dict(budget=0), ValueError, ["budget = 0"]),
                 (dict(budget=2.5), TypeError, ["budget = 2.5"]),
                 (dict(seed=-1), ValueError, ["seed = -1"]),
                 (dict(population=1), ValueError, ["population = 1"]),
                 (dict(optimizer="LN_SBPLX", population=8), ValueError, ["population = 8", "LN_SBPLX has none"]),
                 (dict(replace=1), TypeError, ["replace = 1 (int)", "bool"]),
                 (dict(out=3), TypeError, ["out = 3 (int)", "path"])]
        for kwargs, error, needles in cases:
            with self.assertRaises(error, msg=kwargs) as raised:
                swarmtune.optimize(bowl, SPACE, **kwargs)
            for needle in needles:
                self.assertIn(needle, str(raised.exception), kwargs)
        with self.assertRaises(TypeError) as raised:
            swarmtune.optimize(42, SPACE)
        self.assertIn("fn = 42 (int): must be a callable", str(raised.exception))

    def test_population_sets_the_generation(self):
        fn = Recorder()
        swarmtune.optimize(fn, SPACE, budget=40, population=10)
        # Generation 0 is ten distinct uniform draws; the rest are bred from it.
        self.assertEqual(len({json.dumps(p, sort_keys=True) for p in fn.points[:10]}), 10)

    def test_help_shows_the_arguments_and_their_types(self):
        doc = swarmtune.optimize.__doc__
        self.assertIn("optimize(fn: Callable[[dict], float], space: Union[dict, str, os.PathLike], *, "
                      "optimizer: str = 'ga', budget: int = 1000, seed: int = 1, direction: str = 'maximize', out: "
                      "Optional[Union[str, os.PathLike]] = None, replace: bool = False, population: Optional[int] = "
                      "None) -> dict", doc)
        for words in ("fn (Callable[[dict], float])", "space (dict | str | os.PathLike)", "budget (int)",
                      "direction (str)", "Returns a dict"):
            self.assertIn(words, doc)
        self.assertIn("__init__(self: swarmtune.AskTell, space: Union[dict, str, os.PathLike], *, optimizer: str = "
                      "'ga'", swarmtune.AskTell.__init__.__doc__)


def has_optuna():
    """Whether the Python the optuna-* optimisers run (/usr/bin/python3) has Optuna."""
    return subprocess.run(["/usr/bin/python3", "-c", "import optuna"], capture_output=True).returncode == 0


@unittest.skipUnless(has_optuna(), "no Optuna for /usr/bin/python3 (Debian's python3-optuna)")
class OptunaThroughTheObjective(unittest.TestCase):
    def test_optuna_tpe_runs_on_a_callable(self):
        fn = Recorder()
        result = swarmtune.optimize(fn, SPACE, optimizer="optuna-tpe", budget=25, seed=1, direction="minimize")
        self.assertEqual(result["evaluations"], 25)
        self.assertEqual(result["value"], min(bowl(p) for p in fn.points))
        for p in fn.points:
            self.assertEqual(list(p), ["x", "y", "n", "kind"])


class AskTell(unittest.TestCase):
    def loop(self, opt, f):
        while (p := opt.ask()) is not None:
            opt.tell(p, f(p))

    def test_the_points_are_those_optimize_evaluates(self):
        for optimizer in ("ga", "cmaes", "LN_SBPLX"):
            opt = swarmtune.AskTell(SPACE, optimizer=optimizer, seed=4, budget=300, direction="minimize")
            told = []
            while (p := opt.ask()) is not None:
                self.assertEqual(list(p), ["x", "y", "n", "kind"])
                self.assertIs(type(p["n"]), int)
                self.assertIn(p["kind"], ("a", "b", "c"))
                told.append(bowl(p))
                opt.tell(p, told[-1])
            self.assertIsNone(opt.ask())   # over, and stays over
            result = swarmtune.optimize(bowl, SPACE, optimizer=optimizer, seed=4, budget=300, direction="minimize")
            self.assertEqual(told, result["values"], optimizer)
            self.assertEqual(opt.evaluations, result["evaluations"])
            self.assertEqual(opt.best, {"params": result["params"], "value": result["value"]})

    def test_best_in_the_direction(self):
        opt = swarmtune.AskTell({"x": (0.0, 1.0)}, budget=50)
        self.assertIsNone(opt.best)
        self.loop(opt, lambda p: p["x"])
        self.assertEqual(opt.best["value"], opt.best["params"]["x"])
        high = opt.best["value"]
        low = swarmtune.AskTell({"x": (0.0, 1.0)}, budget=50, direction="minimize")
        self.loop(low, lambda p: p["x"])
        self.assertLess(low.best["value"], high)

    def test_a_generation_is_asked_whole_and_told_in_any_order(self):
        opt = swarmtune.AskTell(SPACE, population=8, seed=1)
        points = [opt.ask() for _ in range(8)]   # generation 0's distinct genotypes
        self.assertEqual(len(opt.outstanding), 8)
        with self.assertRaises(RuntimeError) as raised:
            opt.ask()
        self.assertIn("waits for the values of the 8 point(s) asked and not yet told", str(raised.exception))
        for p in reversed(points):            # in any order; a copy of the dict is the same point
            opt.tell(dict(p), bowl(p))
        self.assertEqual(opt.outstanding, [])
        self.assertIsNotNone(opt.ask())       # generation 1, bred from them

    def test_a_point_not_asked_or_told_twice_is_refused(self):
        opt = swarmtune.AskTell(SPACE, optimizer="LN_SBPLX")
        p = opt.ask()
        with self.assertRaises(RuntimeError):  # NLopt asks one point at a time
            opt.ask()
        with self.assertRaises(ValueError) as raised:
            opt.tell({"x": 9.0, "y": 0.0, "n": 0, "kind": "a"}, 1.0)
        self.assertIn("not a point ask() returned and not yet told (1 outstanding)", str(raised.exception))
        with self.assertRaises(TypeError) as raised:
            opt.tell(p, "good")
        self.assertIn("value = 'good' (str)", str(raised.exception))
        with self.assertRaises(ValueError) as raised:
            opt.tell(p, math.nan)
        self.assertIn("value = nan: must be finite", str(raised.exception))
        with self.assertRaises(TypeError):
            opt.tell([1, 2], 1.0)
        opt.tell(p, 1.0)
        with self.assertRaises(ValueError):
            opt.tell(p, 1.0)                  # told already

    def test_dropping_it_mid_run_stops_its_thread(self):
        def threads():
            return len(os.listdir("/proc/self/task"))   # the process's threads, the optimiser's among them
        for optimizer in ("ga", "LN_SBPLX", "cmaes", "ga+LN_SBPLX"):
            before = threads()
            opt = swarmtune.AskTell(SPACE, optimizer=optimizer)
            opt.ask()
            self.assertEqual(threads(), before + 1, optimizer)
            del opt   # mid-batch: the optimiser's objective is waiting for a value
            gc.collect()
            self.assertEqual(threads(), before, optimizer)

    def test_bad_arguments_are_named(self):
        with self.assertRaises(ValueError) as raised:
            swarmtune.AskTell(SPACE, budget=0)
        self.assertIn("budget = 0", str(raised.exception))
        with self.assertRaises(ValueError) as raised:
            swarmtune.AskTell({"x": (1.0, 0.0)})
        self.assertIn("space['x']", str(raised.exception))
        opt = swarmtune.AskTell(SPACE)
        with self.assertRaises(ValueError) as raised:
            opt.write(tempfile.mkdtemp())
        self.assertIn("nothing told yet", str(raised.exception))


def read_csv(path):
    with open(path, newline="") as f:
        return list(csv.DictReader(f))


class RunFolder(unittest.TestCase):
    def setUp(self):
        self.tmp = tempfile.mkdtemp(prefix="optimize_test-")

    def test_optimize_writes_a_refine_folder_with_fn_s_values(self):
        out = os.path.join(self.tmp, "run")
        result = swarmtune.optimize(bowl, SPACE, budget=200, seed=5, direction="minimize", out=out)
        self.assertEqual(result["out"], out)
        rows = read_csv(os.path.join(out, "evaluations.csv"))
        self.assertEqual(list(rows[0]), ["index", "phase", "round", "x", "y", "n", "kind", "fitness", "valid",
                                         "simulations", "cumulative"])
        self.assertEqual([float(r["fitness"]) for r in rows], result["values"])   # fn's own values
        with open(os.path.join(out, "best.json")) as f:
            best = json.load(f)
        self.assertEqual((best["engine"], best["direction"], best["algorithm"]), ("python", "minimize", "ga"))
        self.assertEqual(best["fitness"], result["value"])
        self.assertEqual({k: best[k] for k in ("x", "y", "kind")},
                         {k: result["params"][k] for k in ("x", "y", "kind")})
        self.assertEqual(best["n"], result["params"]["n"])
        self.assertEqual(best["objective"]["callable"], "__main__.bowl")
        # The space recorded is a space file of the same space: the same run again from it.
        recorded = os.path.join(self.tmp, "space.toml")
        with open(recorded, "w") as f:
            f.write(best["objective"]["space"])
        again = swarmtune.optimize(bowl, recorded, budget=200, seed=5, direction="minimize")
        self.assertEqual(again["values"], result["values"])
        # Another run's results are not overwritten unless asked.
        with self.assertRaises(FileExistsError) as raised:
            swarmtune.optimize(bowl, SPACE, budget=10, out=out)
        self.assertIn("replace=True", str(raised.exception))
        swarmtune.optimize(bowl, SPACE, budget=10, out=out, replace=True)
        self.assertEqual(len(read_csv(os.path.join(out, "evaluations.csv"))), 10)
        with self.assertRaises(NotADirectoryError):
            swarmtune.optimize(bowl, SPACE, budget=10, out=os.path.join(out, "best.json"))

    def test_nothing_is_written_when_fn_raises(self):
        out = os.path.join(self.tmp, "stopped")

        def fn(p):
            raise ZeroDivisionError
        with self.assertRaises(ZeroDivisionError):
            swarmtune.optimize(fn, SPACE, budget=10, out=out)
        self.assertFalse(os.path.exists(os.path.join(out, "best.json")))

    @unittest.skipUnless(BINARY and os.access(BINARY, os.X_OK), "no SWARMTUNE_BINARY")
    def test_swarmtune_report_draws_it(self):
        if subprocess.run(["/usr/bin/python3", "-c", "import numpy, plotly"], capture_output=True).returncode:
            self.skipTest("/usr/bin/python3 has no plotly (python3-plotly)")
        runs = {"optimize": os.path.join(self.tmp, "optimize"), "asktell": os.path.join(self.tmp, "asktell")}
        swarmtune.optimize(bowl, SPACE, optimizer="cmaes", budget=150, seed=2, direction="minimize",
                           out=runs["optimize"])
        opt = swarmtune.AskTell(SPACE, seed=2, budget=100)
        while (p := opt.ask()) is not None:
            opt.tell(p, -bowl(p))
            if opt.evaluations == 50:
                opt.write(runs["asktell"])      # a checkpoint; the same folder again below
        opt.write(runs["asktell"])
        for kind, folder in runs.items():
            done = subprocess.run([BINARY, "report", folder], capture_output=True, text=True, timeout=120)
            self.assertEqual(done.returncode, 0, done.stderr)
            with open(os.path.join(folder, "report.html")) as f:
                page = f.read()
            with open(os.path.join(folder, "best.json")) as f:
                best = json.load(f)
            for name in ("x", "y", "n", "kind"):
                m = re.search(r'id="answer-parameter-' + name + r'" data-value="([^"]*)"', page)
                exact = str(best[name]) if name == "kind" else repr(float(best[name]))
                self.assertEqual(m.group(1), exact, (kind, name))
            self.assertEqual(float(re.search(r'id="answer-fitness" data-value="([^"]*)"', page).group(1)),
                             best["fitness"])
            curve = json.loads(re.search(r'<script type="application/json" id="data-refine-curve">(.*?)</script>',
                                         page, re.S).group(1))
            values = [float(r["fitness"]) for r in read_csv(os.path.join(folder, "evaluations.csv"))]
            self.assertEqual(curve["fitness"], values)
            running = (np.minimum if best["direction"] == "minimize" else np.maximum).accumulate(values)
            self.assertEqual(curve["best_so_far"], list(running), kind)
            start = page.index("/* plotly.js")      # the page less the embedded plotly.js
            text = page[:start] + page[page.index("</script>", start):]
            self.assertIn("AskTell" if kind == "asktell" else "__main__.bowl", text)
            for word in ("theta", "θ", "runs of the program"):
                self.assertNotIn(word, text, kind)
        self.assertEqual(len(read_csv(os.path.join(runs["asktell"], "evaluations.csv"))), 100)


if __name__ == "__main__":
    unittest.main(verbosity=2)
