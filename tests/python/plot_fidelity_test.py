#!/usr/bin/python3
"""experiments/plot_fidelity.py ridge: the picture a user gets from a ridge CSV, its --mark and
--variants options, and one clear refusal of a bad --mark. Run by /usr/bin/python3 (matplotlib);
skipped (77) without it."""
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

SCRIPT = os.path.join(os.environ.get("SWARMTUNE_SOURCE_DIR", os.path.join(os.path.dirname(__file__), "..", "..")),
                      "experiments", "plot_fidelity.py")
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


if __name__ == "__main__":
    unittest.main(verbosity=2)
