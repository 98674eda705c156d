#!/usr/bin/env python3
"""experiments/calibration_conflicts.py on the committed calibration run folder writes exactly the
committed results/calibration/conflicts.md (a summary left behind by its run fails here), and on a
small made-up points file counts what it must: who meets each target, the pairs never met
together, and the Pareto front.

Usage: calibration_conflicts_test.py SOURCE_DIR
"""
import json
import os
import subprocess
import sys
import tempfile

root = sys.argv[1] if len(sys.argv) > 1 else "."
script = os.path.join(root, "experiments", "calibration_conflicts.py")
failures = []

with tempfile.TemporaryDirectory() as tmp:
    out = os.path.join(tmp, "conflicts.md")
    # The script names its input as given: run it from the root, as its documented command does.
    subprocess.run([sys.executable, script, "results/calibration", "--out", out], check=True, cwd=root)
    with open(out, encoding="utf-8") as f, open(os.path.join(root, "results/calibration/conflicts.md"), encoding="utf-8") as g:
        if f.read() != g.read():
            failures.append("results/calibration/conflicts.md is not what calibration_conflicts.py writes from "
                            "results/calibration/points.jsonl: rerun the command in results/calibration/README.md")

    # Three candidates over two targets a and b: x meets a, y meets b, z meets neither but is
    # best on a's error among those that miss it. a and b are never met together.
    run = os.path.join(tmp, "run")
    os.mkdir(run)
    with open(os.path.join(run, "points.jsonl"), "w", encoding="utf-8") as f:
        for name, ea, eb, loss in (("x", 0.0, 2.0, 2.0), ("y", 3.0, 0.0, 3.0), ("z", 1.0, 1.0, 2.0)):
            f.write(json.dumps({"phase": "train", "rho": {"x": 1.0, "y": 10.0, "z": 100.0}[name], "loss": loss,
                                "terms": {"a": {"error": ea}, "b": {"error": eb}}}) + "\n")
    result = subprocess.run([sys.executable, script, run], capture_output=True, text=True)
    if result.returncode != 0:
        failures.append(f"made-up run: exit {result.returncode}: {result.stderr.strip()}")
    else:
        text = result.stdout
        # x, y and z are all on the front: none is at least as good as another on both errors.
        for expected in ("3 training candidates", "| `a` | `b` | 1 | 1 | 0 |", "(3 candidates;",
                         "| `a` | 1 | 1 – 1 |", "| `b` | 1 | 10 – 10 |"):
            if expected not in text:
                failures.append(f"made-up run: no '{expected}' in:\n{text}")

if failures:
    print("calibration_conflicts_test: FAIL")
    for f in failures:
        print("  " + f)
    sys.exit(1)
print("calibration_conflicts_test: PASS")
