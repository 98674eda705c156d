#!/usr/bin/python3
"""Plots of a `swarmtune compare` directory: the median (and IQR band) of the held-out fitness of
each optimiser's best-so-far against the simulations used, and where the runs ended in
(theta, log10 rho) next to the paper's (1, 600).

Usage: /usr/bin/python3 experiments/plot_compare.py DIR [MORE_DIR ...] [--out DIR/compare.png]

More directories (another compare run, experiments/optuna/compare.py's) are drawn on the same
axes; the titles, region and landscape come from the first.
"""
import argparse
import csv
import json
import math
import os

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("dir")
    parser.add_argument("more", nargs="*", help="more directories drawn on the same axes")
    parser.add_argument("--out", default=None)
    args = parser.parse_args()
    curve, runs = [], []
    for folder in [args.dir] + args.more:
        with open(os.path.join(folder, "curve.csv")) as f:
            curve += list(csv.DictReader(f))
        with open(os.path.join(folder, "runs.csv")) as f:
            runs += list(csv.DictReader(f))
    summary = {}
    path = os.path.join(args.dir, "compare.json")
    if os.path.exists(path):
        with open(path) as f:
            summary = json.load(f)
    names = list(dict.fromkeys(r["optimiser"] for r in curve))
    colours = plt.rcParams["axes.prop_cycle"].by_key()["color"]
    fig, (left, right) = plt.subplots(1, 2, figsize=(13, 5.2))
    for k, name in enumerate(names):
        rows = [r for r in curve if r["optimiser"] == name]
        x = [int(r["simulations"]) for r in rows]
        med = [float(r["median"]) for r in rows]
        q1 = [float(r["q1"]) for r in rows]
        q3 = [float(r["q3"]) for r in rows]
        c = colours[k % len(colours)]
        offset = (k - (len(names) - 1) / 2) * 0.006 * max(x)   # keep error bars apart
        xs = [v + offset for v in x]
        left.plot(xs, med, marker="o", color=c, label=name)
        left.errorbar(xs, med, yerr=[[m - a for m, a in zip(med, q1)],
                                     [b - m for m, b in zip(med, q3)]],
                      color=c, capsize=3, linestyle="none")
    land = summary.get("landscape")
    if land:
        left.axhline(land["best_fitness"], color="grey", linestyle="--", linewidth=1,
                     label=f"landscape best {land['best_fitness']:.3f} (training trials)")
        left.axhline(land["best_fitness"] - summary.get("delta", 0.0), color="grey",
                     linestyle=":", linewidth=1, label=f"δ = {summary.get('delta', 0.0)} below it")
    left.set_xlabel("training simulations used")
    left.set_ylabel("held-out fitness of the best-so-far (median, IQR)")
    held = summary.get("held_out_trials_per_variant", "?")
    left.set_title(f"{summary.get('repeats', '?')} runs per optimiser, held-out {held} trials "
                   "per variant")
    left.legend(fontsize=8)
    final = max(int(r["checkpoint"]) for r in runs)
    for k, name in enumerate(names):
        pts = [r for r in runs if r["optimiser"] == name and int(r["checkpoint"]) == final]
        right.scatter([float(r["theta"]) for r in pts], [float(r["log10_rho"]) for r in pts],
                      color=colours[k % len(colours)], label=name, alpha=0.75, s=28)
    region = summary.get("region")
    if region:
        right.add_patch(plt.Rectangle(
            (region["theta"] - region["half_width_theta"],
             region["log10_rho"] - region["half_width_log10_rho"]),
            2 * region["half_width_theta"], 2 * region["half_width_log10_rho"], fill=False,
            edgecolor="red", linestyle="--", label="region around (1, 600)"))
    right.plot([1.0], [math.log10(600.0)], marker="*", markersize=15, color="red",
               linestyle="none", label="paper (θ = 1, ρ = 600)")
    if land:
        right.plot([land["best_theta"]], [land["best_log10_rho"]], marker="o", markersize=11,
                   markerfacecolor="none", markeredgecolor="black", linestyle="none",
                   label="landscape best")
    right.set_xlim(-0.02, 1.02)
    right.set_ylim(-0.2, 9.2)
    right.set_xlabel("θ")
    right.set_ylabel("log10 ρ")
    right.set_title(f"best-so-far at {summary.get('budget', '?')} simulations")
    right.legend(fontsize=7, loc="lower left")
    fig.tight_layout()
    out = args.out or os.path.join(args.dir, "compare.png")
    fig.savefig(out, dpi=110)
    print(out)


if __name__ == "__main__":
    main()
