#!/usr/bin/python3
"""A test program for --objective-command over a space with no theta or rho: two reals x and y,
an integer n and a categorical kind (tests/support/mixed_space.toml). It insists on getting exactly
--x --y --n --kind and --seed, once each, and exits 3 naming what else it got, so a test that runs
it through evolve, refine or compare fails if the engine passes anything the space does not declare.
Its value is a seeded-noise bowl (higher is better) whose top is x = 2, y = -1, n = 3, kind = b.
With SWARMTUNE_TEST_ARGS_LOG set, it appends its argument list to that file (one line a run)."""
import math
import os
import random
import sys

expected = {"--x", "--y", "--n", "--kind", "--seed"}
args = sys.argv[1:]
names = args[0::2]
if len(args) % 2 or sorted(names) != sorted(expected):
    sys.exit(f"mixed_objective.py: want exactly {sorted(expected)}, got {args}")
value = dict(zip(names, args[1::2]))
log = os.environ.get("SWARMTUNE_TEST_ARGS_LOG")
if log:
    with open(log, "a") as f:
        f.write(" ".join(args) + "\n")
x, y = float(value["--x"]), float(value["--y"])
n = value["--n"]
if n != str(int(float(n))) or "." in n:
    sys.exit(f"mixed_objective.py: --n {n} is not a whole number")
kind = value["--kind"]
if kind not in ("a", "b", "c"):
    sys.exit(f"mixed_objective.py: --kind {kind} is not one of a, b, c")
bonus = {"a": 0.0, "b": 0.3, "c": 0.1}[kind]
noise = random.Random(int(value["--seed"])).gauss(0.0, 0.01)
print(f"{bonus - ((x - 2.0) ** 2 + (y + 1.0) ** 2) / 10.0 - abs(int(n) - 3) * 0.05 + noise:.12g}")
