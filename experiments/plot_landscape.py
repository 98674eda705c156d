#!/usr/bin/python3
"""Heat map of a `swarmtune landscape` CSV: fitness over (theta, log10 rho), with the paper's
(theta = 1, rho = 600) and the grid's best marked.

Usage: /usr/bin/python3 experiments/plot_landscape.py landscape.csv [--out landscape.png]
           [--mark RUN/best.json ...]   (each GA run's answer, labelled with the run's folder)
(Debian's python3 has matplotlib; the one first on PATH may not.)
"""
import argparse
import csv
import json
import math
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("csv")
    parser.add_argument("--out", default=None, help="PNG (default: CSV name with .png)")
    parser.add_argument("--title", default=None)
    parser.add_argument("--mark", action="append", default=[], metavar="BEST_JSON",
                        help="a GA run's best.json: its answer is drawn and labelled (repeatable)")
    args = parser.parse_args()
    marks = []
    for path in args.mark:
        try:
            best = json.loads(Path(path).read_text())
            marks.append((Path(path).parent.name, float(best["theta"]), float(best["rho"]),
                          float(best["fitness"])))
        except (OSError, ValueError, KeyError, TypeError) as e:
            raise SystemExit(f"{path}: not a best.json with theta, rho and fitness ({e})")
    with open(args.csv) as f:
        rows = list(csv.DictReader(f))
    if not rows:
        raise SystemExit(f"{args.csv}: no rows")
    ni = max(int(r["i"]) for r in rows) + 1
    nj = max(int(r["j"]) for r in rows) + 1
    grid = np.full((nj, ni), np.nan)
    thetas = np.full(ni, np.nan)
    genes = np.full(nj, np.nan)
    tied = []   # cells whose 95% CI reaches the best cell's: not distinguishable from it
    for r in rows:
        i, j = int(r["i"]), int(r["j"])
        grid[j, i] = float(r["fitness"])
        thetas[i] = float(r["theta"])
        genes[j] = float(r["log10_rho"])
    best = max(rows, key=lambda r: float(r["fitness"]))
    have_ci = "ci_low" in rows[0] and "ci_high" in rows[0]
    if have_ci:
        floor = float(best["ci_low"])
        tied = [r for r in rows if r is not best and float(r["ci_high"]) >= floor]
        half = np.median([(float(r["ci_high"]) - float(r["ci_low"])) / 2 for r in rows])

    def edges(centres):
        if len(centres) == 1:
            return np.array([centres[0] - 0.5, centres[0] + 0.5])
        mid = (centres[1:] + centres[:-1]) / 2
        return np.concatenate(([2 * centres[0] - mid[0]], mid, [2 * centres[-1] - mid[-1]]))

    fig, ax = plt.subplots(figsize=(7.5, 6))
    mesh = ax.pcolormesh(edges(thetas), edges(genes), grid, cmap="viridis", shading="flat",
                         vmin=0.0)
    fig.colorbar(mesh, ax=ax, label="fitness  n·(1−s/T)·(d/T)·c")
    ax.plot([1.0], [math.log10(600.0)], marker="*", markersize=16, color="red",
            markeredgecolor="white", linestyle="none", clip_on=False, label="paper (θ = 1, ρ = 600)")
    ax.plot([float(best["theta"])], [float(best["log10_rho"])], marker="o", markersize=11,
            markerfacecolor="none", markeredgecolor="white", markeredgewidth=2, linestyle="none",
            label=f"grid best: θ = {float(best['theta']):.2f}, log10 ρ = "
                  f"{float(best['log10_rho']):.2f}, fitness {float(best['fitness']):.3f}")
    for k, (name, theta, rho, fitness) in enumerate(marks):
        ax.plot([theta], [math.log10(rho)], marker="Dsv^"[k % 4], markersize=9, color="magenta",
                markeredgecolor="white", linestyle="none", clip_on=False,
                label=f"GA {name}: θ = {theta:.2f}, log10 ρ = {math.log10(rho):.2f}, held-out {fitness:.3f}")
    if tied:
        ax.plot([float(r["theta"]) for r in tied], [float(r["log10_rho"]) for r in tied], ".", color="white",
                markersize=3, linestyle="none",
                label=f"95% CI reaches the best cell's ({len(tied)} of {len(rows)} cells)")
    # θ is a probability: the axis stops at the outer cells' edges, inside [0, 1] (half cells at the ends).
    ax.set_xlim(max(0.0, edges(thetas)[0]), min(1.0, edges(thetas)[-1]))
    ax.set_xlabel("θ (leave probability when alone)")
    ax.set_ylabel("log10 ρ (density weight)")
    sims = rows[0].get("simulations", "?")
    noise = f"; median 95% CI ±{half:.2f}" if have_ci else ""
    ax.set_title(args.title or f"fitness landscape, {sims} simulations per point{noise}")
    ax.legend(loc="lower right" if marks else "upper left", fontsize=8, framealpha=0.85)
    fig.tight_layout()
    out = args.out or args.csv.rsplit(".", 1)[0] + ".png"
    fig.savefig(out, dpi=120)
    print(out)


if __name__ == "__main__":
    main()
