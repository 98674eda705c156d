#!/usr/bin/python3
"""The Python module against the command line: evaluate() gives `swarmtune evaluate --json`'s
bytes, simulate() gives `swarmtune simulate --out trace.csv`'s trace, bad arguments raise an
exception naming the argument, and the GIL is released while simulations run.

Run by ctest with PYTHONPATH set to the module's folder and SWARMTUNE_BINARY to the binary.
"""
import json
import os
import re
import subprocess
import sys
import tempfile
import threading
import time
import unittest

import numpy as np

import swarmtune

BINARY = os.environ["SWARMTUNE_BINARY"]
PROTOCOL = os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "support", "small_protocol.toml")
WALL = re.compile(r'"wall_s":[-+0-9.eE]+')


def cli(*args):
    done = subprocess.run([BINARY, *args], capture_output=True, text=True)
    if done.returncode != 0:
        raise AssertionError(f"swarmtune {' '.join(args)} failed: {done.stderr}")
    return done.stdout


def without_wall(text):
    """The one field that differs between two runs: the wall-clock time."""
    stripped, count = WALL.subn('"wall_s":0', text)
    assert count == 1, f"expected one wall_s in {text!r}"
    return stripped


class Evaluate(unittest.TestCase):
    def test_json_equals_the_command_lines_byte_for_byte(self):
        for theta, rho, seed, threads in ((0.7, 300.0, 5, 1), (0.05, 2.5e6, 11, 2)):
            text = cli("evaluate", PROTOCOL, "--theta", repr(theta), "--rho", repr(rho), "--seed",
                       str(seed), "--threads", str(threads), "--json")
            module = swarmtune.evaluate_json({"theta": theta, "rho": rho}, protocol=PROTOCOL,
                                             seed=seed, threads=threads)
            self.assertEqual(without_wall(module + "\n"), without_wall(text))
            as_dict = swarmtune.evaluate({"theta": theta, "rho": rho}, protocol=PROTOCOL, seed=seed,
                                         threads=threads)
            expected = json.loads(text)
            del expected["wall_s"], as_dict["wall_s"]
            self.assertEqual(as_dict, expected)

    def test_trials_and_protocol_text_as_the_cli_flags(self):
        with open(PROTOCOL) as f:
            toml = f.read()
        text = cli("evaluate", PROTOCOL, "--theta", "0.3", "--rho", "40", "--trials", "3", "--seed",
                   "2", "--threads", "1", "--json")
        module = swarmtune.evaluate_json({"theta": 0.3, "log10_rho": 1.6020599913279623},
                                         protocol_toml=toml, trials=3, seed=2, threads=1)
        expected, got = json.loads(text), json.loads(module)
        self.assertEqual(got["simulations"], 6)
        self.assertAlmostEqual(got["rho"], 40.0, places=9)   # 10^log10(40) rounds
        for key in ("fitness", "n", "s", "d", "c", "variants", "simulations"):
            self.assertEqual(got[key], expected[key], key)

    def test_other_scenario_settings_reach_the_simulation(self):
        # An N-dimensional space's parameter (ga/space.h) by its key: same seed, other numbers,
        # and the key echoed in the JSON; an unknown key is named.
        paper = swarmtune.evaluate({"theta": 1.0, "rho": 600.0}, protocol=PROTOCOL, seed=3)
        short = swarmtune.evaluate({"theta": 1.0, "rho": 600.0, "mean_run_duration": 0.5},
                                   protocol=PROTOCOL, seed=3)
        self.assertNotIn("mean_run_duration", paper)
        self.assertEqual(short["mean_run_duration"], 0.5)
        self.assertNotEqual([v["s"] for v in paper["variants"]] + [paper["n"]],
                            [v["s"] for v in short["variants"]] + [short["n"]])
        # The same point through the command line's --set: the same bytes.
        text = cli("evaluate", PROTOCOL, "--theta", "1", "--rho", "600", "--seed", "3",
                   "--set", "mean_run_duration=0.5", "--json")
        module = swarmtune.evaluate_json({"theta": 1.0, "rho": 600.0, "mean_run_duration": 0.5},
                                         protocol=PROTOCOL, seed=3)
        self.assertEqual(without_wall(module + "\n"), without_wall(text))
        with self.assertRaisesRegex(ValueError, "unknown key 'wheel'.*mean_run_duration"):
            swarmtune.evaluate({"theta": 1.0, "rho": 600.0, "wheel": 1.0}, protocol=PROTOCOL)

    def test_same_seed_same_numbers_at_any_thread_count(self):
        one = swarmtune.evaluate({"theta": 0.5, "rho": 1e4}, protocol=PROTOCOL, seed=9, threads=1)
        two = swarmtune.evaluate({"theta": 0.5, "rho": 1e4}, protocol=PROTOCOL, seed=9, threads=2)
        for d in (one, two):
            del d["wall_s"], d["threads"]
        self.assertEqual(one, two)
        other = swarmtune.evaluate({"theta": 0.5, "rho": 1e4}, protocol=PROTOCOL, seed=10, threads=1)
        self.assertNotEqual([v["s"] for v in other["variants"]] + [other["d"]],
                            [v["s"] for v in one["variants"]] + [one["d"]])

    def test_held_out_stream_uses_other_trials(self):
        args = dict(protocol=PROTOCOL, seed=3, threads=1)
        train = swarmtune.evaluate({"theta": 0.2, "rho": 1e5}, **args)
        held = swarmtune.evaluate({"theta": 0.2, "rho": 1e5}, stream="held_out", **args)
        again = swarmtune.evaluate({"theta": 0.2, "rho": 1e5}, stream="held_out", **args)
        del train["wall_s"], held["wall_s"], again["wall_s"]
        self.assertEqual(held, again)
        self.assertNotEqual((train["s"], train["d"]), (held["s"], held["d"]))


class Simulate(unittest.TestCase):
    def test_trace_equals_the_command_lines_trace_csv(self):
        with tempfile.TemporaryDirectory() as tmp:
            path = os.path.join(tmp, "trace.csv")
            cli("simulate", "--theta", "0.4", "--rho", "900", "--seed", "7", "--duration", "200",
                "--out", path)
            with open(path) as f:
                header = f.readline().strip().split(",")
            expected = np.loadtxt(path, delimiter=",", skiprows=1, ndmin=2)
        trace = swarmtune.simulate({"theta": 0.4, "rho": 900.0}, seed=7, duration=200.0)
        self.assertEqual(header[:2], ["t", "outside"])
        self.assertEqual(trace.dtype, np.float64)
        self.assertEqual(trace.shape, expected.shape)
        self.assertEqual(trace.shape[1], len(header))
        self.assertTrue(np.array_equal(trace, expected))
        # Every robot is somewhere: outside plus on each resource is the group size.
        self.assertTrue(np.all(trace[:, 1:].sum(axis=1) == trace[0, 1:].sum()))

    def test_seed_and_robots_change_the_run(self):
        a = swarmtune.simulate(seed=1, duration=100.0)
        b = swarmtune.simulate(seed=2, duration=100.0)
        self.assertFalse(np.array_equal(a, b))
        self.assertEqual(swarmtune.simulate(robots=4, duration=50.0)[0, 1:].sum(), 4)


    def test_numpy_numbers_are_numbers(self):
        # numpy's integers are not Python ints; they still say they are whole numbers (__index__).
        a = swarmtune.simulate({"theta": np.float64(1.0), "rho": np.int64(600)}, seed=np.int64(3),
                               robots=np.int32(4), duration=50.0)
        b = swarmtune.simulate({"theta": 1.0, "rho": 600.0}, seed=3, robots=4, duration=50.0)
        self.assertTrue(np.array_equal(a, b))
        with self.assertRaises(ValueError):   # a float is no seed, numpy's or not
            swarmtune.simulate(seed=np.float64(3.0), duration=50.0)

    def test_numpy_scalars_and_arrays_of_shape_nothing_are_numbers_and_other_shapes_are_named(self):
        # Issue 40: an array of shape () is its one value; float32, int8 ... are numbers; an array
        # of another shape, a huge int, an empty statistic are named errors, not a crash or a NaN.
        plain = swarmtune.simulate({"theta": 0.25, "rho": 600.0}, seed=3, robots=4, duration=50.0)
        for theta, rho, seed, robots, duration in (
                (np.array(0.25), np.array(600), np.array(3), np.array(4, dtype=np.int8), np.array(50.0)),
                (np.float32(0.25), np.uint16(600), np.uint64(3), np.int16(4), np.float16(50.0))):
            same = swarmtune.simulate({"theta": theta, "rho": rho}, seed=seed, robots=robots, duration=duration)
            self.assertTrue(np.array_equal(plain, same))
        self.assertEqual(swarmtune.quantile(np.array([1, 2, 3, 4], dtype=np.int8), np.float32(0.5)), 2.5)
        for value in (np.zeros((2, 2)), np.array([]), np.array([1.0])):
            with self.assertRaisesRegex(TypeError, re.escape(f"params['theta'] = an array of shape {value.shape}")):
                swarmtune.simulate({"theta": value})
        with self.assertRaisesRegex(TypeError, r"values\[1\] = an array of shape \(2,\)"):
            swarmtune.quantile([1.0, np.zeros(2)], 0.5)
        with self.assertRaisesRegex(OverflowError, r"params\['rho'\] = an int of 1329 bits: too large"):
            swarmtune.evaluate({"theta": 0.5, "rho": 10**400}, protocol=PROTOCOL)
        with self.assertRaisesRegex(ValueError, r"values = \[\]: a quantile needs at least one value"):
            swarmtune.quantile([], 0.5)
        with self.assertRaisesRegex(ValueError, "between -inf and inf"):
            swarmtune.quantile([-np.inf, np.inf], 0.5)
        with self.assertRaisesRegex(TypeError, r"seed = None \(NoneType\)"):
            swarmtune.simulate(seed=None)
        with self.assertRaisesRegex(TypeError, r"params\['theta'\] = True \(bool\).*not a bool"):
            swarmtune.simulate({"theta": True})

    def test_help_shows_the_types(self):
        first = swarmtune.evaluate.__doc__.splitlines()[0]
        self.assertNotIn("handle", first)
        for part in ("params: dict", "trials: Optional[int] = None", "seed: int = 1", "engine: str = 'robot'"):
            self.assertIn(part, first)
        self.assertIn("values: Sequence[float], q: float", swarmtune.quantile.__doc__)

    def test_version_and_the_new_readings(self):
        self.assertRegex(swarmtune.__version__, r"^\d+\.\d+")
        self.assertIn(swarmtune.__version__, cli("--version"))
        a = swarmtune.simulate({"theta": 1.0, "rho": 600.0, "count_range": 0.02, "leave_per_second": 1},
                               seed=5, duration=300.0)
        b = swarmtune.simulate({"theta": 1.0, "rho": 600.0}, seed=5, duration=300.0)
        self.assertEqual(a.shape, b.shape)
        with self.assertRaises(ValueError) as raised:
            swarmtune.simulate({"theta": 1.0, "rho": 1.0, "wheel_colour": 1.0})
        self.assertIn("count_range", str(raised.exception))


class Stubs(unittest.TestCase):
    """experiments/python/swarmtune.pyi, the type stubs installed beside the module: every
    function the module has, with its parameter names in order (keyword-only after *), every
    class with its constructor's and methods' parameters and its properties, and nothing the
    module lacks."""

    @staticmethod
    def stub_parameters(node):
        a = node.args
        return [x.arg for x in a.posonlyargs + a.args] + ["*"] * bool(a.kwonlyargs) + [x.arg for x in a.kwonlyargs]

    @staticmethod
    def module_parameters(function):
        first = function.__doc__.splitlines()[0]  # pybind11: name(a: T, *, b: T = x) -> R
        inside = first[first.index("(") + 1:first.rindex(") ->")]
        return [part.split(":")[0].split("=")[0].strip() for part in re.split(r",\s*(?![^\[]*\])", inside)
                if part.strip()]

    def test_every_function_is_declared_with_the_modules_parameters(self):
        import ast
        stub = os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "..", "experiments", "python",
                            "swarmtune.pyi")
        with open(stub) as f:
            tree = ast.parse(f.read())
        declared = {}
        for node in tree.body:
            if isinstance(node, ast.FunctionDef):
                declared[node.name] = self.stub_parameters(node)
            elif isinstance(node, ast.ClassDef) and not any(isinstance(b, ast.Name) and b.id == "TypedDict"
                                                            for b in node.bases):
                members = {}
                for item in node.body:
                    if isinstance(item, ast.FunctionDef):
                        is_property = any(isinstance(d, ast.Name) and d.id == "property" for d in item.decorator_list)
                        members[item.name] = "property" if is_property else self.stub_parameters(item)
                declared[node.name] = members
        self.assertIn("__version__", {t.target.id for t in tree.body if isinstance(t, ast.AnnAssign)})
        module = {}
        for name in dir(swarmtune):
            obj = getattr(swarmtune, name)
            if name.startswith("_") or not callable(obj):
                continue
            if isinstance(obj, type):  # a class: its constructor, methods and properties
                members = {"__init__": self.module_parameters(obj.__init__)}
                for member, value in vars(obj).items():
                    if member.startswith("_"):
                        continue
                    members[member] = "property" if isinstance(value, property) else self.module_parameters(value)
                module[name] = members
            else:
                module[name] = self.module_parameters(obj)
        self.assertEqual(sorted(declared), sorted(module))
        for name, params in module.items():
            self.assertEqual(declared[name], params, name)


class BadInput(unittest.TestCase):
    def check(self, error, needles, function, *args, **kwargs):
        with self.assertRaises(error) as raised:
            function(*args, **kwargs)
        for needle in needles:
            self.assertIn(needle, str(raised.exception))

    def test_each_bad_argument_is_named(self):
        ok = {"theta": 0.5, "rho": 10.0}
        e = swarmtune.evaluate
        self.check(ValueError, ["params['theta']", "1.5", "[0, 1]"], e, {"theta": 1.5, "rho": 1.0})
        self.check(ValueError, ["params['rho']", "-2", ">= 0"], e, {"theta": 0.5, "rho": -2})
        self.check(ValueError, ["'gamma'", "theta", "rho"], e, {"theta": 0.5, "rho": 1.0, "gamma": 2})
        self.check(ValueError, ["'rho'", "missing"], e, {"theta": 0.5})
        self.check(ValueError, ["'theta'", "missing"], e, {"rho": 5.0})
        self.check(ValueError, ["rho or log10_rho"], e, {"theta": 0.5, "rho": 1.0, "log10_rho": 0.0})
        self.check(ValueError, ["params['theta']", "finite"], e, {"theta": float("nan"), "rho": 1.0})
        self.check(TypeError, ["params", "dict"], e, [0.5, 10.0])
        self.check(TypeError, ["params['theta']", "number"], e, {"theta": "0.5", "rho": 1.0})
        self.check(ValueError, ["trials = 0", "[1, 1000000]"], e, ok, protocol=PROTOCOL, trials=0)
        self.check(TypeError, ["trials = 2.5"], e, ok, protocol=PROTOCOL, trials=2.5)
        self.check(ValueError, ["seed = -1", "18446744073709551615"], e, ok, protocol=PROTOCOL, seed=-1)
        self.check(ValueError, ["seed = 18446744073709551616"], e, ok, protocol=PROTOCOL, seed=2**64)
        self.check(ValueError, ["threads = 5000", "[0, 4096]"], e, ok, protocol=PROTOCOL, threads=5000)
        self.check(TypeError, ["threads = True"], e, ok, protocol=PROTOCOL, threads=True)
        self.check(FileNotFoundError, ["protocol = '/nonexistent.toml'", "no such file"], e, ok,
                   protocol="/nonexistent.toml")
        with open(PROTOCOL) as f:
            bad = f.read().replace("robots = 6", "robots = 'x'")
        self.check(ValueError, ["protocol_toml", "robots"], e, ok, protocol_toml=bad)
        self.check(ValueError, ["protocol and protocol_toml"], e, ok, protocol=PROTOCOL, protocol_toml="")
        self.check(ValueError, ["engine = 'warp'", "robot", "ssa"], e, ok, protocol=PROTOCOL, engine="warp")
        self.check(ValueError, ["stream = 'test'", "held_out"], e, ok, protocol=PROTOCOL, stream="test")
        s = swarmtune.simulate
        self.check(ValueError, ["duration = 0", "[0.001, 1e9]"], s, duration=0)
        self.check(ValueError, ["robots = 0"], s, robots=0)
        self.check(FileNotFoundError, ["scenario = '/nope.toml'"], s, scenario="/nope.toml")
        # A directory or a device is named as what it is, not "no such file".
        with tempfile.TemporaryDirectory() as tmp:
            self.check(IsADirectoryError, ["protocol = '" + tmp + "'", "is a directory"], e, ok, protocol=tmp)
            self.check(IsADirectoryError, ["scenario = '" + tmp + "'", "is a directory"], s, scenario=tmp)
        self.check(ValueError, ["scenario = '/dev/null'", "not a regular file"], s, scenario="/dev/null")
        self.check(ValueError, ["params['theta']"], s, {"theta": 2.0})


class Gil(unittest.TestCase):
    def test_python_runs_while_a_simulation_runs(self):
        # While the worker is inside simulate(), this thread must get to run Python: it records
        # when; with the GIL held throughout, no record could fall inside the call.
        span = {}

        def work():
            span["start"] = time.monotonic()
            # ≈ 3.6 M robot-steps, 0.1–0.3 s: long enough on a quiet machine too (40 robots for
            # 1200 s took 0.0196 s once, under the 0.02 s this test needs to tell).
            swarmtune.simulate(robots=100, duration=3600.0)
            span["end"] = time.monotonic()

        worker = threading.Thread(target=work)
        ticks = []
        worker.start()
        while worker.is_alive():
            ticks.append(time.monotonic())
            time.sleep(0.001)
        worker.join()
        length = span["end"] - span["start"]
        inside = [t for t in ticks if span["start"] + 0.25 * length < t < span["end"] - 0.25 * length]
        self.assertGreater(length, 0.02, "the simulation is too short to tell")
        self.assertGreater(len(inside), 0, f"no Python ran during a {length:.3f} s simulation")


class Helpers(unittest.TestCase):
    def test_protocol_info_and_statistics(self):
        info = swarmtune.protocol_info(PROTOCOL, trials=5)
        self.assertEqual(info["total_trials"], 10)
        self.assertEqual([v["name"] for v in info["variants"]], ["larger", "smaller"])
        self.assertEqual(swarmtune.protocol_info()["total_trials"], 100)   # the paper's 50 + 50
        self.assertEqual(swarmtune.quantile([1.0, 2.0, 3.0, 4.0], 0.5), 2.5)
        self.assertTrue(np.allclose(swarmtune.holm([0.01, 0.04, 0.03]), [0.03, 0.06, 0.06]))
        w = swarmtune.wilcoxon([1, 2, 3, 4, 5, 6], [0, 0, 0, 0, 0, 0])
        self.assertEqual((w["n"], w["w_minus"]), (6, 0.0))
        self.assertAlmostEqual(w["p"], 2 / 64)
        seeds = swarmtune.repeat_seeds(1, 0)
        self.assertEqual(len({seeds["training"], seeds["start"], seeds["optimiser"]}), 3)
        self.assertNotEqual(swarmtune.repeat_seeds(1, 1), seeds)
        box = [(0.0, 1.0), (0.0, 9.0)]
        x = swarmtune.start_point(1, 0, box)
        self.assertTrue(0.0 <= x[0] < 1.0 and 0.0 <= x[1] < 9.0)
        self.assertEqual(x, swarmtune.start_point(1, 0, box))



class StatisticsRefuseWhatTheyCannotAnswer(unittest.TestCase):
    """Property tests on 200 random inputs each (numpy seed 7), with NaN and inf mixed in: the
    statistics helpers answer what has an answer and raise ValueError, naming the place, for
    what has none."""

    def setUp(self):
        self.rng = np.random.default_rng(7)

    def sample(self, n):
        x = self.rng.normal(size=n)
        x[self.rng.random(n) < 0.1] = np.inf
        return [float(v) for v in x]

    def test_quantile_is_an_order_statistic_and_refuses_nan_and_q_outside(self):
        for _ in range(200):
            values = self.sample(int(self.rng.integers(1, 12)))
            qs = sorted(float(q) for q in self.rng.random(3))
            got = [swarmtune.quantile(values, q) for q in qs]
            self.assertTrue(all(a <= b for a, b in zip(got, got[1:])), (values, qs, got))
            self.assertTrue(min(values) <= got[0] and got[-1] <= max(values))
            with_nan = values + [float("nan")]
            with self.assertRaisesRegex(ValueError, rf"values\[{len(values)}\] = nan"):
                swarmtune.quantile(with_nan, 0.5)
        for q in (-0.1, 1.5, float("nan"), float("inf")):
            with self.assertRaisesRegex(ValueError, r"q = .*: must be in \[0, 1\]"):
                swarmtune.quantile([1.0, 2.0], q)

    def test_wilcoxon_p_is_a_probability_symmetric_in_its_sides_and_inf_minus_inf_is_refused(self):
        for _ in range(200):
            n = int(self.rng.integers(1, 15))
            a, b = self.sample(n), self.sample(n)
            for i in range(n):   # inf − inf has no sign: keep those pairs out of the property
                if a[i] == b[i] == np.inf:
                    b[i] = 0.0
            w, v = swarmtune.wilcoxon(a, b), swarmtune.wilcoxon(b, a)
            self.assertTrue(0.0 <= w["p"] <= 1.0, (a, b, w))
            self.assertAlmostEqual(w["p"], v["p"])
            self.assertEqual((w["w_plus"], w["w_minus"]), (v["w_minus"], v["w_plus"]))
        with self.assertRaisesRegex(ValueError, r"a\[1\] − b\[1\] = inf − inf"):
            swarmtune.wilcoxon([1.0, float("inf")], [0.0, float("inf")])
        with self.assertRaisesRegex(ValueError, r"b\[0\] = nan"):
            swarmtune.wilcoxon([1.0], [float("nan")])
        with self.assertRaisesRegex(ValueError, "a has 2 values and b 1"):
            swarmtune.wilcoxon([1.0, 2.0], [1.0])

    def test_holm_never_lowers_a_p_value_keeps_the_order_and_refuses_non_probabilities(self):
        for _ in range(200):
            p = [float(v) for v in self.rng.random(int(self.rng.integers(1, 10)))]
            adjusted = swarmtune.holm(p)
            self.assertEqual(len(adjusted), len(p))
            for i in range(len(p)):
                self.assertTrue(p[i] <= adjusted[i] <= 1.0)
                for j in range(len(p)):
                    if p[i] < p[j]:
                        self.assertLessEqual(adjusted[i], adjusted[j])
        for bad in (-0.01, 1.01, float("nan"), float("inf")):
            with self.assertRaisesRegex(ValueError, r"p\[1\] = .*"):
                swarmtune.holm([0.5, bad])

    def test_start_point_lies_in_its_box_and_refuses_an_empty_inverted_or_infinite_one(self):
        for repeat in range(200):
            lo = self.rng.normal(size=2)
            box = [(float(l), float(l + w)) for l, w in zip(lo, self.rng.random(2) + 0.01)]
            x = swarmtune.start_point(3, repeat, box)
            self.assertTrue(all(a <= v <= b for v, (a, b) in zip(x, box)), (x, box))
        for bad in ([(1.0, 0.0)], [(0.0, float("inf"))], [(float("nan"), 1.0)], [(0.5, 0.5)], []):
            with self.assertRaises(ValueError):
                swarmtune.start_point(1, 0, bad)

if __name__ == "__main__":
    unittest.main(verbosity=2)
