#!/usr/bin/python3
"""Plots of a `swarmtune evolve` run directory.

    /usr/bin/python3 experiments/plot_evolution.py DIR

writes DIR/fitness.png (best, best-so-far and mean training fitness per generation, ±1 std band, and the
held-out re-evaluation of the answer with its 95% CI when best.json exists) and
DIR/population.png (every genotype evaluated, in the (theta, log10 rho) plane coloured by
generation, and each gene over the generations; beyond 100 generations both as densities, with
each gene's median per generation; the paper's theta = 1, rho = 600 marked).
Reads generations.csv, evaluations.jsonl (or its .gz) and best.json; needs matplotlib (python3-matplotlib).
"""

import csv
import gzip
import json
import math
import os
import statistics
import sys

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import matplotlib.colors  # noqa: E402

PAPER_THETA, PAPER_RHO = 1.0, 600.0


def read_generations(path):
    with open(path, newline="") as f:
        rows = list(csv.DictReader(f))
    return {key: [float(r[key]) for r in rows] for key in rows[0]} if rows else {}


def read_evaluations(path):
    """The run's evaluations; a run committed with `evolve --gzip-evaluations` may hold only
    evaluations.jsonl.gz."""
    train, held = [], []
    if not os.path.exists(path) and os.path.exists(path + ".gz"):
        path += ".gz"
    with (gzip.open(path, "rt") if path.endswith(".gz") else open(path)) as f:
        for line in f:
            line = line.strip()
            if not line:
                continue
            try:
                e = json.loads(line)
            except json.JSONDecodeError:
                continue  # a line cut by a killed run
            (held if e.get("phase") == "held_out" else train).append(e)
    return train, held


def log_rho(e):
    return math.log10(e["rho"]) if e["rho"] > 0 else float("nan")


def plot_fitness(run_dir, gens, best):
    fig, ax = plt.subplots(figsize=(8, 5))
    g = gens["generation"]
    mean, std = gens["mean_fitness"], gens["std_fitness"]
    ax.fill_between(g, [m - s for m, s in zip(mean, std)], [m + s for m, s in zip(mean, std)],
                    color="tab:blue", alpha=0.15, linewidth=0, label="mean ± 1 std")
    ax.plot(g, mean, color="tab:blue", linewidth=1.2, label="mean (training)")
    ax.plot(g, gens["best_fitness"], color="tab:red", linewidth=1.0, label="best of the generation (training)")
    so_far, top = [], float("-inf")
    for b in gens["best_fitness"]:
        top = max(top, b)
        so_far.append(top)
    # A maximum of noisy estimates: it only rises, and overstates the true best fitness.
    ax.step(g, so_far, where="post", color="darkred", linewidth=1.6, linestyle="--",
            label="best so far (training; biased up by the noise)")
    if len(g) > 100:  # long runs: the trend under the generation-to-generation trial noise
        w = max(5, len(g) // 50)
        b = gens["best_fitness"]
        smooth = [sum(b[max(0, i - w + 1):i + 1]) / len(b[max(0, i - w + 1):i + 1])
                  for i in range(len(b))]
        ax.plot(g, smooth, color="darkred", linewidth=2.0, label=f"best, {w}-generation mean")
    if best is not None:
        lo, hi = best["ci"]
        ax.errorbar([g[-1]], [best["fitness"]], yerr=[[best["fitness"] - lo], [hi - best["fitness"]]],
                    fmt="o", color="black", capsize=4,
                    label=f"answer, held-out ({best['trials']} trials, 95% CI)")
    ax.set_xlabel("generation")
    ax.set_ylabel("fitness  n·(1−s/T)·(d/T)·c")
    ax.set_ylim(bottom=0)
    ax.grid(alpha=0.3)
    ax.legend(loc="upper center", bbox_to_anchor=(0.5, -0.14), ncol=3, fontsize=8, frameon=False)
    title = "GA fitness per generation"
    if best is not None:
        title += f" — answer θ = {best['theta']:.3f}, ρ = {best['rho']:.4g}"
    ax.set_title(title, fontsize=10)
    fig.tight_layout()
    out = os.path.join(run_dir, "fitness.png")
    fig.savefig(out, dpi=120)
    plt.close(fig)
    return out


DENSE_GENERATIONS = 100  # beyond this many generations the population is drawn as a density


def median_per_generation(gen, values):
    by = {}
    for g, v in zip(gen, values):
        by.setdefault(g, []).append(v)
    return {g: statistics.median(by[g]) for g in sorted(by)}


def plot_population(run_dir, train, best):
    gen = [e["generation"] for e in train]
    theta = [e["theta"] for e in train]
    lrho = [log_rho(e) for e in train]
    last = max(gen) if gen else 0
    fig = plt.figure(figsize=(11, 4.5))
    grid = fig.add_gridspec(2, 2, width_ratios=[1.1, 1.4])
    ax = fig.add_subplot(grid[:, 0])
    # Beyond DENSE_GENERATIONS the points hide each other: draw how many fell in each cell instead.
    dense = last + 1 > DENSE_GENERATIONS
    if dense:
        counts, _, _, sc = ax.hist2d(theta, lrho, bins=[50, 45], range=[[0, 1], [0, 9]], cmap="viridis",
                                     norm=matplotlib.colors.LogNorm(), cmin=1)
    else:
        sc = ax.scatter(theta, lrho, c=gen, cmap="viridis", s=14, alpha=0.8, linewidths=0)
    ax.plot([PAPER_THETA], [math.log10(PAPER_RHO)], marker="*", color="red", markersize=14,
            markeredgecolor="black", linestyle="none", label="paper (1, 600)")
    if best is not None:
        ax.plot([best["theta"]], [math.log10(best["rho"])], marker="X", color="white",
                markersize=10, markeredgecolor="black", linestyle="none", label="answer")
    ax.set_xlim(-0.02, 1.02)
    ax.set_ylim(-0.2, 9.2)
    ax.set_xlabel("θ")
    ax.set_ylabel("log10 ρ")
    ax.legend(loc="lower left", fontsize=8)
    fig.colorbar(sc, ax=ax, label="genotypes per cell (log scale)" if dense else "generation")
    ax.set_title(f"every genotype evaluated ({len(theta)}{', as a density' if dense else ''})", fontsize=10)
    for row, (values, label, ref, top) in enumerate(
            [(theta, "θ", PAPER_THETA, 1.0), (lrho, "log10 ρ", math.log10(PAPER_RHO), 9.0)]):
        a = fig.add_subplot(grid[row, 1])
        if dense:
            a.hist2d(gen, values, bins=[min(200, last + 1), 40], range=[[-0.5, last + 0.5], [0, top]],
                     cmap="Blues", norm=matplotlib.colors.LogNorm(), cmin=1)
            medians = median_per_generation(gen, values)
            a.plot(list(medians), list(medians.values()), color="black", linewidth=0.8, label="median")
            if row == 0:
                a.legend(loc="lower right", fontsize=8)
        else:
            a.scatter(gen, values, s=10, alpha=0.5, color="tab:blue", linewidths=0)
        a.axhline(ref, color="red", linewidth=0.8, linestyle="--")
        a.set_ylabel(label)
        a.set_xlim(-0.5, last + 0.5)
        a.grid(alpha=0.3)
        if row == 1:
            a.set_xlabel("generation")
        else:
            a.set_title("the population over the generations (dashed: paper)", fontsize=10)
    fig.tight_layout()
    out = os.path.join(run_dir, "population.png")
    fig.savefig(out, dpi=120)
    plt.close(fig)
    return out


def main(argv):
    if len(argv) != 2:
        print(__doc__, file=sys.stderr)
        return 2
    run_dir = argv[1]
    gens = read_generations(os.path.join(run_dir, "generations.csv"))
    if not gens:
        print(f"{run_dir}/generations.csv has no generations yet", file=sys.stderr)
        return 1
    train, _ = read_evaluations(os.path.join(run_dir, "evaluations.jsonl"))
    best_path = os.path.join(run_dir, "best.json")
    best = json.load(open(best_path)) if os.path.exists(best_path) else None
    print(plot_fitness(run_dir, gens, best))
    print(plot_population(run_dir, train, best))
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv))
