#!/usr/bin/python3
"""experiments/compare_join.py: comparisons run in pieces join into the comparison run at once.

`swarmtune compare` runs three optimisers together, and again split over two directories; the
join of the two must give the together-run's table and paired tests byte for byte (Holm over all
three pairs, not within each piece: on these seeds ga vs xnes has p = 0.125, which Holm over
three pairs makes 0.375) and the same rows; directories of different experiments
or sharing an optimiser are refused with one line naming the file and the field.
Arguments: SWARMTUNE_BINARY REPO_ROOT WORK_DIR; PYTHONPATH must reach the module.
"""
import os
import shutil
import subprocess
import sys
import unittest

BINARY, ROOT, WORK = sys.argv[1:4]
PROTOCOL = os.path.join(ROOT, "tests", "support", "small_protocol.toml")
JOIN = os.path.join(ROOT, "experiments", "compare_join.py")
COMMON = ["--trials", "1", "--budget", "8", "--repeats", "5", "--held-out-trials", "2",
          "--checkpoints", "2", "--threads", "1"]


def compare(out, optimisers, seed="3"):
    subprocess.run([BINARY, "compare", PROTOCOL, *COMMON, "--seed", seed, "--optimisers", optimisers,
                    "--out", out], check=True, capture_output=True)


def join(*dirs, out):
    return subprocess.run([sys.executable, JOIN, *dirs, "--out", out], capture_output=True, text=True)


def text(folder, name):
    with open(os.path.join(folder, name)) as f:
        return f.read()


class CompareJoin(unittest.TestCase):
    @classmethod
    def setUpClass(cls):
        shutil.rmtree(WORK, ignore_errors=True)
        cls.dir = {n: os.path.join(WORK, n) for n in ("together", "a", "b", "other_seed", "joined")}
        compare(cls.dir["together"], "ga,LN_SBPLX,xnes")
        compare(cls.dir["a"], "ga")
        compare(cls.dir["b"], "LN_SBPLX,xnes")
        compare(cls.dir["other_seed"], "LN_BOBYQA", seed="4")
        cls.done = join(cls.dir["a"], cls.dir["b"], out=cls.dir["joined"])

    def test_join_equals_the_comparison_run_at_once(self):
        self.assertEqual(self.done.returncode, 0, self.done.stderr)
        for name in ("tests.csv", "table.csv", "curve.csv", "table.txt"):
            self.assertEqual(text(self.dir["joined"], name), text(self.dir["together"], name), name)
        tests = text(self.dir["joined"], "tests.csv").splitlines()
        self.assertEqual(len(tests), 1 + 3)
        ga_xnes = [line.split(",") for line in tests if line.startswith("ga,xnes,")]
        self.assertEqual(len(ga_xnes), 1)
        # p and p_holm of the exact signed-rank test for these runs (xnes with seed paths of its
        # own, distinct from cmaes's): a change here means the runs changed.
        self.assertEqual((float(ga_xnes[0][8]), float(ga_xnes[0][9])), (1.0, 1.0))
        for name in ("runs.csv", "evaluations.csv"):   # the same rows, grouped by directory
            joined, together = (text(self.dir[k], name).splitlines() for k in ("joined", "together"))
            self.assertEqual(joined[0], together[0], name)
            self.assertEqual(sorted(joined[1:]), sorted(together[1:]), name)
        self.assertIn("3 optimisers from 2 directories", self.done.stdout)

    def test_different_seeds_are_refused_naming_the_field(self):
        done = join(self.dir["a"], self.dir["other_seed"], out=os.path.join(WORK, "refused"))
        self.assertEqual(done.returncode, 2)
        self.assertIn("other_seed/compare.json: 'seed' is 4 but", done.stderr)
        self.assertEqual(len(done.stderr.strip().splitlines()), 1, done.stderr)
        self.assertFalse(os.path.exists(os.path.join(WORK, "refused")))

    def test_an_optimiser_in_two_directories_is_refused(self):
        done = join(self.dir["a"], self.dir["together"], out=os.path.join(WORK, "refused2"))
        self.assertEqual(done.returncode, 2)
        self.assertIn("optimiser 'ga' is also in", done.stderr)

    def test_a_directory_without_a_comparison_is_refused(self):
        empty = os.path.join(WORK, "empty")
        os.makedirs(empty, exist_ok=True)
        done = join(self.dir["a"], empty, out=os.path.join(WORK, "refused3"))
        self.assertEqual(done.returncode, 2)
        self.assertIn("empty/compare.json: cannot read", done.stderr)


if __name__ == "__main__":
    unittest.main(argv=sys.argv[:1], verbosity=2)
