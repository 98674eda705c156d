#!/usr/bin/python3
"""A stand-in for a user's own experiment (an ARGoS run, a lab script), as swarmtune's
--objective-command runs it: parameters as --NAME VALUE, a --seed, the fitness (higher is better)
on the last line of stdout. Here a smooth hill in (theta, log10 rho, gain) with seeded noise:
its maximum is at theta = 0.6, rho = 1e4, gain = 2.5.

    swarmtune refine --objective-command 'experiments/objective/example.py' \\
        --space experiments/objective/space.toml --algorithm LN_SBPLX --budget 200
"""
import argparse
import math
import random
import sys

parser = argparse.ArgumentParser()
parser.add_argument("--theta", type=float, required=True)
parser.add_argument("--rho", type=float, required=True)
parser.add_argument("--gain", type=float, default=2.5)
parser.add_argument("--seed", type=int, required=True)
a = parser.parse_args()
if not (0.0 <= a.theta <= 1.0 and a.rho >= 1.0):
    sys.exit(f"example.py: theta = {a.theta}, rho = {a.rho}: outside theta in [0, 1], rho >= 1")
noise = random.Random(a.seed).gauss(0.0, 0.02)
x = ((a.theta - 0.6) / 0.4) ** 2 + ((math.log10(a.rho) - 4.0) / 3.0) ** 2 + ((a.gain - 2.5) / 2.0) ** 2
print(f"theta {a.theta} rho {a.rho} gain {a.gain}: hill {math.exp(-x):.6f}", file=sys.stderr)
print("progress lines on stdout are fine; the last one is the fitness")
print(f"{math.exp(-x) + noise:.12g}")
