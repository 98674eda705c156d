#!/usr/bin/python3
"""Pictures of the simulator-fidelity results (results/history/README.md, "Does the simulator behave like
the paper's?"):
  plot_fidelity.py ridge RIDGE.csv [OLD_LANDSCAPE.csv] OUT.png [--title=TEXT] [--mark=RHO:LABEL] [--variants]
      fitness along one theta (the CSV's); --mark draws a second line at RHO (e.g. the calibrated
      rho*), --variants each variant's own fitness (the CSV's fitness_NAME columns)
  plot_fidelity.py capacity CAPACITY.csv OUT.png                 robots hosted per radius vs equation 2's S
  plot_fidelity.py target-size TARGET_SIZE_PAIRS.csv OUT.png     pairwise win shares per group size
"""
import csv
import math
import os
import sys

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402


def rows(path):
    with open(path) as f:
        return list(csv.DictReader(f))


def save(fig, out):
    tmp = out + ".tmp.png"
    fig.savefig(tmp, dpi=120, bbox_inches="tight")
    os.replace(tmp, out)
    print("wrote", out)


def ridge(new_csv, old_csv, out, title=None, mark=None, variants=False):
    fig, ax = plt.subplots(figsize=(8, 4.5))
    new = sorted(rows(new_csv), key=lambda r: float(r["log10_rho"]))
    x = [float(r["log10_rho"]) for r in new]
    ax.fill_between(x, [float(r["ci_low"]) for r in new], [float(r["ci_high"]) for r in new], color="tab:blue",
                    alpha=0.2, lw=0)
    ax.plot(x, [float(r["fitness"]) for r in new], "o-", color="tab:blue", ms=3,
            label=f"this simulator, ρ with D = events / c_ref (crowded D ≈ 1), {new[0]['simulations']} trials per point")
    if old_csv:
        old = sorted((r for r in rows(old_csv) if float(r["theta"]) == 1.0), key=lambda r: float(r["log10_rho"]))
        xo = [float(r["log10_rho"]) for r in old]
        ax.plot(xo, [float(r["fitness"]) for r in old], "s--", color="tab:gray", ms=3,
                label=f"before (main a9b40c1), ρ with D = events / e_max, {old[0]['simulations']} trials per point")
    if variants:
        for name, colour in zip((k[len("fitness_"):] for k in new[0] if k.startswith("fitness_")),
                                ("tab:orange", "tab:green", "tab:purple", "tab:brown")):
            ax.plot(x, [float(r["fitness_" + name]) for r in new], "-", color=colour, lw=1,
                    label=f"variant '{name}' alone")
    ax.axvline(math.log10(600), color="tab:red", ls=":", lw=1.5)
    label_y = 0.42 if variants else 0.02  # above the curves where the legend takes the bottom right
    ax.annotate("paper: ρ = 600", (math.log10(600), label_y), color="tab:red", rotation=90, ha="right", va="bottom")
    if mark:
        rho, label = mark
        ax.axvline(math.log10(rho), color="tab:purple", ls="--", lw=1.2)
        ax.annotate(label, (math.log10(rho), label_y), color="tab:purple", rotation=90, ha="right", va="bottom")
    ax.set_xlabel("log10 ρ")
    ax.set_ylabel("fitness n·(1 − s/T)·(d/T)·c  (95% CI)")
    theta = float(new[0]["theta"])
    ax.set_title(title or f"Paper protocol fitness along θ = {theta:g} ({new[0]['simulations']} trials per point)")
    ax.set_xlim(0, 9)
    ax.set_ylim(0, max(0.6, ax.get_ylim()[1]))
    ax.legend(loc="lower right" if variants else "upper left", fontsize=8)
    ax.grid(alpha=0.3)
    save(fig, out)


def capacity(cap_csv, out):
    r = sorted(rows(cap_csv), key=lambda r: float(r["radius"]))
    x = [float(v["radius"]) for v in r]
    n = int(r[0]["robots"])
    fig, ax = plt.subplots(figsize=(7, 4.5))
    filled = [float(v["filled"]) for v in r]
    lo = [f - int(v["filled_min"]) for f, v in zip(filled, r)]
    hi = [int(v["filled_max"]) - f for f, v in zip(filled, r)]
    ax.errorbar(x, filled, yerr=[lo, hi], fmt="o-", capsize=3, color="tab:blue",
                label=f"simulator: robots on it after {1} h, group released off it (mean, min–max of {r[0]['runs']} runs)")
    ax.plot(x, [float(v["kept"]) for v in r], "^", color="tab:green", ms=5,
            label="simulator: robots still on it after 1 h, released on it (as many as can be placed)")
    xs = [x[0] + (x[-1] - x[0]) * k / 100 for k in range(101)]
    ax.plot(xs, [n * (v / 0.25) ** 2 for v in xs], "--", color="tab:orange", label="equation 2: S = N·(r / 0.25 m)²")
    ax.axhline(n, color="gray", lw=0.8)
    ax.axvline(0.25, color="tab:red", ls=":", lw=1.2)
    ax.annotate("paper's target 0.25 m", (0.252, 11.5), color="tab:red", ha="left", va="center", fontsize=8)
    ax.set_ylim(0, n + 2)
    ax.set_xlabel("resource radius (m)")
    ax.set_ylabel("robots hosted (θ = 0: nobody decides to leave)")
    ax.set_title(f"Capacity emerges from the 10 cm avoidance range: {n} robots, 1 m arena")
    ax.legend(loc="lower right", fontsize=7.5)
    ax.grid(alpha=0.3)
    save(fig, out)


def target_size(pairs_csv, out):
    p = rows(pairs_csv)
    groups = sorted({int(v["robots"]) for v in p})
    fig, axes = plt.subplots(1, len(groups), figsize=(5.8 * len(groups), 4.8), squeeze=False)
    fig.subplots_adjust(wspace=0.45)
    for ax, n in zip(axes[0], groups):
        g = [v for v in p if int(v["robots"]) == n]
        radii = sorted({float(v["radius_a"]) for v in g} | {float(v["radius_b"]) for v in g})
        k = len(radii)
        m = [[math.nan] * k for _ in range(k)]
        for v in g:
            i, j = radii.index(float(v["radius_a"])), radii.index(float(v["radius_b"]))
            t = int(v["trials"])
            m[i][j] = int(v["wins_a"]) / t
            m[j][i] = int(v["wins_b"]) / t
        im = ax.imshow(m, vmin=0, vmax=1, cmap="RdBu", origin="lower")
        for i in range(k):
            for j in range(k):
                if not math.isnan(m[i][j]):
                    ax.text(j, i, f"{m[i][j]:.2f}", ha="center", va="center", fontsize=7)
        labels = [f"{r:g}" for r in radii]
        ax.set_xticks(range(k), labels, rotation=45)
        ax.set_yticks(range(k), labels)
        ax.set_xlabel("offered against (m)")
        ax.set_ylabel("radius (m)")
        ax.set_title(f"N = {n}: share of trials the row radius\nis chosen when offered with the column one", fontsize=10)
        fig.colorbar(im, ax=ax, fraction=0.046)
    save(fig, out)
    return fig


def main():
    title = next((a.split("=", 1)[1] for a in sys.argv if a.startswith("--title=")), None)
    mark = next((a.split("=", 1)[1] for a in sys.argv if a.startswith("--mark=")), None)
    variants = "--variants" in sys.argv
    sys.argv = [a for a in sys.argv if not a.startswith(("--title=", "--mark=")) and a != "--variants"]
    if mark:
        value, _, label = mark.partition(":")
        try:
            rho = float(value)
        except ValueError:
            sys.exit(f"--mark={mark}: RHO must be a number > 0, then ':' and a label")
        if not math.isfinite(rho) or rho <= 0:
            sys.exit(f"--mark={mark}: RHO must be a number > 0, then ':' and a label")
        mark = (rho, label or f"ρ = {rho:g}")
    if len(sys.argv) < 3:
        sys.exit(__doc__)
    kind = sys.argv[1]
    if kind == "ridge":
        ridge(sys.argv[2], sys.argv[3] if len(sys.argv) > 4 else None, sys.argv[-1], title, mark, variants)
    elif kind == "capacity":
        capacity(sys.argv[2], sys.argv[3])
    elif kind == "target-size":
        target_size(sys.argv[2], sys.argv[3])
    else:
        sys.exit(f"unknown plot '{kind}'\n{__doc__}")


if __name__ == "__main__":
    main()
