#!/usr/bin/python3
"""Which calibration targets pull against each other, from a `swarmtune fit-sim` run folder.

    /usr/bin/python3 experiments/calibration_conflicts.py RUN_DIR [--out conflicts.md]

Reads RUN_DIR/points.jsonl (every training candidate: its readings, each target's error, the
loss) and writes a Markdown summary (stdout, or --out atomically):
  - per target: how many candidates meet it, and the range of each searched reading among them;
  - per pair of targets: how many candidates meet both (0 where they never do: a conflict the
    search found no way around), and the most targets any candidate meeting both meets;
  - the Pareto front over the targets' errors among the candidates (none dominated: no other is
    at least as good on every target and better on one), sorted by targets met.
Training measures are on the search's trial counts and are selected, so they are optimistic; a
conflict here is evidence to check on fresh seeds, not a verdict.
"""

import argparse
import json
import os
import sys
import tempfile

READINGS = ["rho", "leave_per_second", "ir_threshold", "count_range", "mean_run_duration", "c_ref"]


def fail(message):
    print(f"calibration_conflicts.py: error: {message}", file=sys.stderr)
    sys.exit(2)


def read_points(run_dir):
    path = os.path.join(run_dir, "points.jsonl")
    points = []
    try:
        with open(path, encoding="utf-8") as f:
            for number, line in enumerate(f, 1):
                if not line.strip():
                    continue
                try:
                    p = json.loads(line)
                except json.JSONDecodeError as e:
                    fail(f"{path}: line {number}: not JSON ({e})")
                if p.get("phase") == "train" and isinstance(p.get("terms"), dict) and p.get("valid", True):
                    points.append(p)
    except OSError as e:
        fail(f"{path}: {e.strerror}")
    if not points:
        fail(f"{path}: no training candidates with their targets' errors")
    return path, points


def met(p, target):
    return p["terms"][target]["error"] == 0


def dominates(a, b, targets):
    ea = [a["terms"][t]["error"] for t in targets]
    eb = [b["terms"][t]["error"] for t in targets]
    return all(x <= y for x, y in zip(ea, eb)) and any(x < y for x, y in zip(ea, eb))


def fmt(v):
    return f"{v:.4g}"


def summary(path, points):
    targets = list(points[0]["terms"])
    readings = [r for r in READINGS if all(r in p for p in points)]
    out = [f"# Conflicts between the calibration targets\n",
           f"From `{path}`: {len(points)} training candidates. A target is met when its error is 0 "
           f"(docs/calibration.md).\n",
           "## Each target: the candidates that meet it\n",
           "| target | met by | " + " | ".join(readings) + " |",
           "|---|---|" + "---|" * len(readings)]
    for t in targets:
        these = [p for p in points if met(p, t)]
        ranges = [f"{fmt(min(p[r] for p in these))} – {fmt(max(p[r] for p in these))}" if these else "—"
                  for r in readings]
        out.append(f"| `{t}` | {len(these)} | " + " | ".join(ranges) + " |")
    out += ["", "## Pairs never met together\n",
            "Pairs of targets that no candidate meets both of, with how many meet each.\n",
            "| target A | target B | meet A | meet B | meet both |", "|---|---|---|---|---|"]
    for i, a in enumerate(targets):
        for b in targets[i + 1:]:
            na = sum(met(p, a) for p in points)
            nb = sum(met(p, b) for p in points)
            both = sum(met(p, a) and met(p, b) for p in points)
            if both == 0 and na > 0 and nb > 0:
                out.append(f"| `{a}` | `{b}` | {na} | {nb} | 0 |")
    front = [p for p in points if not any(dominates(q, p, targets) for q in points)]
    front.sort(key=lambda p: (-sum(met(p, t) for t in targets), p["loss"]))
    out += ["", f"## The Pareto front over the {len(targets)} errors ({len(front)} candidates; the 15 that meet most)\n",
            "| met | loss | " + " | ".join(readings) + " | missed |", "|---|---|" + "---|" * len(readings) + "---|"]
    for p in front[:15]:
        missed = ", ".join(f"`{t}`" for t in targets if not met(p, t))
        out.append(f"| {sum(met(p, t) for t in targets)} | {p['loss']:.3g} | " +
                   " | ".join(fmt(p[r]) for r in readings) + f" | {missed} |")
    return "\n".join(out) + "\n"


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("run_dir", metavar="RUN_DIR")
    parser.add_argument("--out", default=None, help="write the Markdown here (default: stdout)")
    args = parser.parse_args()
    text = summary(*read_points(args.run_dir))
    if args.out is None:
        sys.stdout.write(text)
        return
    folder = os.path.dirname(os.path.abspath(args.out))
    fd, tmp = tempfile.mkstemp(dir=folder, prefix=".conflicts-")
    with os.fdopen(fd, "w", encoding="utf-8") as f:
        f.write(text)
    os.replace(tmp, args.out)


if __name__ == "__main__":
    main()
