#!/usr/bin/python3
"""experiments/optuna/compare.py end to end on a tiny problem: TPE and CMA-ES, 2 evaluations
(2-trial studies) each, 2 repeats. Its files must have `swarmtune compare`'s columns, keep the
budget ledger, pair with compare's repeats (same start points), repeat byte for byte with the
same seed, and plot_compare.py must draw them beside a compare run.

Exits 77 (ctest: skipped) when Optuna is not installed for this interpreter.
Arguments: SWARMTUNE_BINARY REPO_ROOT WORK_DIR; PYTHONPATH must reach the module.
"""
import csv
import json
import os
import shutil
import subprocess
import sys
import unittest

try:
    import optuna  # noqa: F401
except ImportError:
    print(f"SKIP: optuna is not installed for {sys.executable} "
          "(experiments/install-deps.sh installs python3-optuna)")
    sys.exit(77)

BINARY, ROOT, WORK = sys.argv[1:4]
PROTOCOL = os.path.join(ROOT, "tests", "support", "small_protocol.toml")
DRIVER = os.path.join(ROOT, "experiments", "optuna", "compare.py")
PLOT = os.path.join(ROOT, "experiments", "plot_compare.py")
# 1 trial per variant = 2 simulations an evaluation; a budget of 4 = 2 evaluations per run.
COMMON = ["--trials", "1", "--budget", "4", "--repeats", "2", "--held-out-trials", "1",
          "--checkpoints", "2", "--threads", "1", "--seed", "3"]
FILES = ("runs.csv", "evaluations.csv", "curve.csv", "table.csv", "tests.csv")


def run(command):
    done = subprocess.run(command, capture_output=True, text=True)
    if done.returncode != 0:
        raise AssertionError(f"{' '.join(command)} exited {done.returncode}:\n{done.stdout}\n{done.stderr}")
    return done


def rows(folder, name):
    with open(os.path.join(folder, name)) as f:
        return list(csv.DictReader(f))


def header(folder, name):
    with open(os.path.join(folder, name)) as f:
        return f.readline()


class OptunaDriver(unittest.TestCase):
    @classmethod
    def setUpClass(cls):
        shutil.rmtree(WORK, ignore_errors=True)
        cls.a, cls.b, cls.cmp = (os.path.join(WORK, n) for n in ("optuna_a", "optuna_b", "compare"))
        for out in (cls.a, cls.b):
            run([sys.executable, DRIVER, PROTOCOL, *COMMON, "--out", out])
        run([BINARY, "compare", PROTOCOL, *COMMON, "--optimisers", "LN_SBPLX", "--out", cls.cmp])

    def test_files_have_compares_columns(self):
        for name in FILES:
            self.assertEqual(header(self.a, name), header(self.cmp, name), name)
        with open(os.path.join(self.a, "compare.json")) as f:
            summary = json.load(f)
        with open(os.path.join(self.cmp, "compare.json")) as f:
            reference = json.load(f)
        # Every key of compare's but its GA and NLopt settings.
        self.assertEqual(set(reference) - set(summary), {"restart", "ga_population", "ga_fraction"})
        self.assertEqual(summary["optimisers"], ["optuna-tpe", "optuna-cmaes"])
        self.assertEqual(summary["checkpoints"], reference["checkpoints"])
        self.assertTrue(os.path.exists(os.path.join(self.a, "table.txt")))

    def test_ledger_two_evaluations_per_study_within_budget(self):
        log = rows(self.a, "evaluations.csv")
        self.assertEqual(len(log), 2 * 2 * 2)   # samplers x repeats x evaluations
        for r in log:
            self.assertEqual(int(r["simulations"]), 2)
            self.assertLessEqual(int(r["cumulative"]), 4)
            self.assertEqual(int(r["cumulative"]), 2 * (int(r["index"]) + 1))
            self.assertEqual(r["phase"], r["optimiser"])
            self.assertTrue(0.0 <= float(r["theta"]) <= 1.0 and 0.0 <= float(r["log10_rho"]) <= 9.0)
            self.assertTrue(0.0 <= float(r["fitness"]) <= 1.0)
        runs = rows(self.a, "runs.csv")
        self.assertEqual(len(runs), 2 * 2 * 2)   # samplers x repeats x checkpoints
        for r in runs:
            self.assertTrue(0.0 <= float(r["held_out_fitness"]) <= 1.0)
        self.assertEqual(len(rows(self.a, "curve.csv")), 2 * 2)
        self.assertEqual(len(rows(self.a, "tests.csv")), 1)

    def test_repeats_pair_with_compares(self):
        starts = {(r["repeat"], r["start_theta"], r["start_log10_rho"]) for r in rows(self.cmp, "runs.csv")}
        ours = {(r["repeat"], r["start_theta"], r["start_log10_rho"]) for r in rows(self.a, "runs.csv")}
        self.assertEqual(ours, starts)
        self.assertEqual(len(ours), 2)

    def test_cmaes_evaluates_compares_start_point_first(self):
        first = [r for r in rows(self.a, "evaluations.csv") if r["optimiser"] == "optuna-cmaes" and r["index"] == "0"]
        starts = {r["repeat"]: (float(r["start_theta"]), float(r["start_log10_rho"])) for r in rows(self.cmp, "runs.csv")}
        self.assertEqual(len(first), 2)
        for r in first:
            theta, gene = starts[r["repeat"]]
            self.assertAlmostEqual(float(r["theta"]), theta, places=12)
            self.assertAlmostEqual(float(r["log10_rho"]), gene, places=12)

    def test_same_seed_same_bytes(self):
        for name in FILES:
            with open(os.path.join(self.a, name)) as f, open(os.path.join(self.b, name)) as g:
                self.assertEqual(f.read(), g.read(), name)

    def test_plot_compare_draws_both(self):
        png = os.path.join(WORK, "both.png")
        run([sys.executable, PLOT, self.a, self.cmp, "--out", png])
        self.assertGreater(os.path.getsize(png), 10_000)

    def test_bad_flag_is_one_clear_error(self):
        done = subprocess.run([sys.executable, DRIVER, PROTOCOL, "--budget", "1", "--out",
                               os.path.join(WORK, "bad")], capture_output=True, text=True)
        self.assertEqual(done.returncode, 2)
        self.assertIn("--budget = 1: must be at least one evaluation = 4 simulations", done.stderr)
        done = subprocess.run([sys.executable, DRIVER, "--samplers", "tpe,grid", "--budget", "100",
                               "--out", os.path.join(WORK, "bad")], capture_output=True, text=True)
        self.assertEqual(done.returncode, 2)
        self.assertIn("unknown sampler 'grid'; valid: tpe, cmaes", done.stderr)


if __name__ == "__main__":
    unittest.main(argv=sys.argv[:1], verbosity=2)
