#!/usr/bin/python3
"""Figure 1 of Campo et al. 2011 from `swarmtune model fig1` output.

Run with Debian's python (it has matplotlib):
    /usr/bin/python3 experiments/plot_fig1.py [results/fig1]

Reads DIR/fig1.csv and DIR/bifurcation.csv (the main run) and, when present, the sensitivity
runs DIR/durations, DIR/group_size, DIR/entry_constant, DIR/entry_area. Writes DIR/fig1.png
(share of trials choosing resource 1 with 95% Wilson intervals, above the ODE's fixed points)
and DIR/fig1_sensitivity.png.
"""

import csv
import os
import sys

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402


def read(path):
    with open(path, newline="") as f:
        return list(csv.DictReader(f))


def curves(rows):
    """Group fig1.csv rows by (robots, duration)."""
    out = {}
    for r in rows:
        out.setdefault((int(r["robots"]), float(r["duration_s"])), []).append(r)
    return out


def col(rows, key):
    return [float(r[key]) for r in rows]


def hours(seconds):
    return f"{seconds / 3600:g} h"


def share_panel(ax, rows, label, color, errors=True):
    x = col(rows, "ratio")
    y = col(rows, "share_resource1")
    if errors:
        lo = [a - b for a, b in zip(y, col(rows, "ci_low"))]
        hi = [b - a for a, b in zip(y, col(rows, "ci_high"))]
        ax.errorbar(x, y, yerr=[lo, hi], fmt="o-", ms=3.5, lw=1.2, capsize=2, color=color, label=label)
    else:
        ax.plot(x, y, "o-", ms=3, lw=1.2, color=color, label=label)


def favours_two_band(bif):
    """Ratios at which some stable fixed point has more individuals on resource 2."""
    ratios = sorted({float(r["ratio"]) for r in bif})
    hit = [
        rr
        for rr in ratios
        if any(
            float(r["ratio"]) == rr and r["stability"] == "stable" and r["favoured_resource"] == "2"
            for r in bif
        )
    ]
    return (min(hit), max(hit)) if hit else None


def main():
    d = sys.argv[1] if len(sys.argv) > 1 else "results/fig1"
    main_rows = read(os.path.join(d, "fig1.csv"))
    bif = read(os.path.join(d, "bifurcation.csv"))
    (n, duration), rows = next(iter(curves(main_rows).items()))
    r1 = float(rows[0]["radius1_m"])

    fig, (top, bottom) = plt.subplots(2, 1, figsize=(7.0, 7.6), sharex=True,
                                      gridspec_kw={"height_ratios": [1.25, 1.0]})
    band = favours_two_band([r for r in bif if int(r["robots"]) == n])
    for ax in (top, bottom):
        ax.set_xscale("log")
        ax.axvline(1.0, color="0.7", lw=0.8, ls=":")
        if band:
            ax.axvspan(band[0], band[1], color="tab:orange", alpha=0.08, lw=0)
    share_panel(top, rows, "chose resource 1 (most individuals at the end)", "tab:blue")
    top.plot(col(rows, "ratio"), [float(r["chose_resource2"]) / float(r["trials"]) for r in rows], "s--", ms=2.5,
             lw=0.9, color="tab:orange", label="chose resource 2")
    top.plot(col(rows, "ratio"), [float(r["ties"]) / float(r["trials"]) for r in rows], "^:", ms=2.5, lw=0.9,
             color="0.45", label="tie (neither)")
    top.axhline(0.5, color="0.8", lw=0.8)
    top.set_ylim(-0.02, 1.02)
    top.set_ylabel("proportion of trials")
    top.set_title(f"Figure 1: Gillespie model of eq. 2, N = {n}, T = {hours(duration)}, "
                  f"{rows[0]['trials']} trials/point, 95% Wilson CI", fontsize=9.5)
    top.legend(fontsize=8, loc="lower left")

    br = [r for r in bif if int(r["robots"]) == n]
    for stab, marker, face in (("stable", "o", None), ("unstable", "o", "none")):
        sel = [r for r in br if r["stability"] == stab]
        x = col(sel, "ratio")
        kw = dict(s=9, linewidths=0.7)
        bottom.scatter(x, [float(r["x1"]) / n for r in sel], marker=marker, color="tab:blue",
                       facecolors=face if face else "tab:blue", label=f"X1*/N, {stab}", **kw)
        bottom.scatter(x, [float(r["x2"]) / n for r in sel], marker=marker, color="tab:orange",
                       facecolors=face if face else "tab:orange", label=f"X2*/N, {stab}", **kw)
    bottom.set_ylim(-0.02, 1.02)
    bottom.set_ylabel("fixed point, share of the group")
    bottom.set_xlabel(f"radius of resource 2 / radius of resource 1 (log scale; r1 = {r1:g} m, S1 = N)")
    title = "ODE fixed points (filled: stable, open: unstable)"
    if band:
        title += f"; shaded: a stable state favours resource 2 ({band[0]:.2f}–{band[1]:.2f})"
    bottom.set_title(title, fontsize=9)
    bottom.legend(fontsize=7.5, loc="center right", ncol=2)
    secax = top.secondary_xaxis("top", functions=(lambda x: x * r1, lambda x: x / r1))
    secax.set_xlabel("radius of resource 2 (m)", fontsize=8)
    fig.tight_layout()
    fig.savefig(os.path.join(d, "fig1.png"), dpi=130)

    # Sensitivity: duration, group size, entry law.
    panels = []
    if os.path.exists(os.path.join(d, "durations", "fig1.csv")):
        cs = curves(read(os.path.join(d, "durations", "fig1.csv")))
        panels.append(("observation time T", [(f"T = {hours(t)}", rr) for (_, t), rr in sorted(cs.items())]))
    if os.path.exists(os.path.join(d, "group_size", "fig1.csv")):
        cs = curves(read(os.path.join(d, "group_size", "fig1.csv")))
        panels.append(("group size N (T = 10 h)", [(f"N = {nn}", rr) for (nn, _), rr in sorted(cs.items())]))
    entry = [("perimeter (default)", rows)]
    for law in ("constant", "area"):
        p = os.path.join(d, f"entry_{law}", "fig1.csv")
        if os.path.exists(p):
            entry.append((law, read(p)))
    if len(entry) > 1:
        panels.append(("entry-rate law μ2/μ1", entry))
    if panels:
        fig, axes = plt.subplots(1, len(panels), figsize=(4.2 * len(panels), 3.6), sharey=True)
        if len(panels) == 1:
            axes = [axes]
        colors = ["tab:green", "tab:blue", "tab:red", "tab:purple"]
        for ax, (title, series) in zip(axes, panels):
            for (label, rr), c in zip(series, colors):
                share_panel(ax, rr, label, c, errors=False)
            ax.set_xscale("log")
            ax.axhline(0.5, color="0.8", lw=0.8)
            ax.set_title(title, fontsize=9.5)
            ax.set_xlabel("r2 / r1 (log scale)")
            ax.legend(fontsize=8, loc="lower left")
        axes[0].set_ylabel("share of trials choosing resource 1")
        fig.tight_layout()
        fig.savefig(os.path.join(d, "fig1_sensitivity.png"), dpi=120)


if __name__ == "__main__":
    main()
