#!/usr/bin/python3
"""experiments/plot_fidelity.py ridge and experiments/plot_choice.py: the pictures a user gets
from ridge CSVs, their options, and one clear refusal of bad input. Run by /usr/bin/python3
(matplotlib); skipped (77) without it."""
import csv
import os
import subprocess
import sys
import tempfile
import unittest

try:
    import matplotlib  # noqa: F401
except ImportError:
    sys.exit(77)

SOURCE = os.environ.get("SWARMTUNE_SOURCE_DIR", os.path.join(os.path.dirname(__file__), "..", ".."))
SCRIPT = os.path.join(SOURCE, "experiments", "plot_fidelity.py")
CHOICE = os.path.join(SOURCE, "experiments", "plot_choice.py")
COLUMNS = ["i", "j", "theta", "log10_rho", "rho", "fitness", "ci_low", "ci_high", "n", "s", "d", "c", "valid",
           "simulations", "fitness_larger", "fitness_smaller"]


def write_ridge(path):
    with open(path, "w", newline="") as f:
        w = csv.writer(f)
        w.writerow(COLUMNS)
        for j in range(5):
            x = 2.0 * j
            fit = 0.1 * j
            w.writerow([0, j, 1, x, 10 ** x, fit, fit - 0.02, fit + 0.02, 1, 100, 200, 0.5, 1, 20, fit + 0.05,
                        fit - 0.05])


def run(*args):
    return subprocess.run([sys.executable, SCRIPT, *args], capture_output=True, text=True)


class Ridge(unittest.TestCase):
    def test_mark_and_variants_draw_a_png(self):
        with tempfile.TemporaryDirectory() as tmp:
            csv_path, png = os.path.join(tmp, "ridge.csv"), os.path.join(tmp, "ridge.png")
            write_ridge(csv_path)
            r = run("ridge", csv_path, png, "--mark=37.8:rho* = 37.8", "--variants", "--title=t")
            self.assertEqual(r.returncode, 0, r.stderr)
            with open(png, "rb") as f:
                self.assertEqual(f.read(8), b"\x89PNG\r\n\x1a\n")
            self.assertFalse(os.path.exists(png + ".tmp.png"))

    def test_a_bad_mark_is_refused_naming_it_and_nothing_is_written(self):
        with tempfile.TemporaryDirectory() as tmp:
            csv_path, png = os.path.join(tmp, "ridge.csv"), os.path.join(tmp, "ridge.png")
            write_ridge(csv_path)
            for bad in ("--mark=abc:x", "--mark=-5:x", "--mark=inf:x", "--mark=nan"):
                r = run("ridge", csv_path, png, bad)
                self.assertNotEqual(r.returncode, 0, bad)
                self.assertIn(bad, r.stderr)
                self.assertIn("RHO must be a number > 0", r.stderr)
                self.assertFalse(os.path.exists(png), bad)


class Choice(unittest.TestCase):
    def test_the_ridges_found_are_drawn_and_the_missing_ones_named(self):
        with tempfile.TemporaryDirectory() as tmp:
            for name in ("present_q0.5_longest", "calibrated_q0.7_first"):
                write_ridge(os.path.join(tmp, name + ".csv"))
            png = os.path.join(tmp, "choice.png")
            r = subprocess.run([sys.executable, CHOICE, tmp, png, "--mark=37.8:rho*"], capture_output=True, text=True)
            self.assertEqual(r.returncode, 0, r.stderr)
            with open(png, "rb") as f:
                self.assertEqual(f.read(8), b"\x89PNG\r\n\x1a\n")
            self.assertIn("present_q0.7_first", r.stderr)  # a quorum seen elsewhere, missing here
            self.assertNotIn("present_q0.5_longest", r.stderr)

    def test_no_ridge_or_a_bad_mark_is_refused_and_nothing_is_written(self):
        with tempfile.TemporaryDirectory() as tmp:
            png = os.path.join(tmp, "choice.png")
            r = subprocess.run([sys.executable, CHOICE, tmp, png], capture_output=True, text=True)
            self.assertNotEqual(r.returncode, 0)
            self.assertIn("no SIM_qQ_EPISODE.csv ridges", r.stderr)
            write_ridge(os.path.join(tmp, "present_q0.5_longest.csv"))
            r = subprocess.run([sys.executable, CHOICE, tmp, png, "--mark=0:x"], capture_output=True, text=True)
            self.assertNotEqual(r.returncode, 0)
            self.assertIn("--mark=0:x: RHO must be a number > 0", r.stderr)
            self.assertFalse(os.path.exists(png))


if __name__ == "__main__":
    unittest.main(verbosity=2)
