#!/usr/bin/python3
"""The paper protocol's fitness along theta = 1 under each reading of "a collective choice"
(results/choice/): one panel per simulator (row) and episode rule (column), one line per quorum.

  plot_choice.py DIR OUT.png [--mark=RHO:LABEL ...]

DIR holds SIM_qQ_EPISODE.csv ridges (swarmtune landscape --theta 1:1:1 ...), SIM in present,
calibrated; Q in 0.5 ... 0.9; EPISODE in longest, first, last. A missing ridge leaves its line out
and says so; none at all is an error. --mark draws a vertical line at RHO in every panel.
"""
import csv
import math
import os
import re
import sys

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402

SIMULATORS = ("present", "calibrated")
EPISODES = ("longest", "first", "last")
NAME = re.compile(r"^(present|calibrated)_q([0-9.]+)_(longest|first|last)\.csv$")


def ridge(path):
    with open(path) as f:
        rows = sorted(csv.DictReader(f), key=lambda r: float(r["log10_rho"]))
    if not rows:
        sys.exit(f"plot_choice.py: {path}: no rows")
    for r in rows:
        if float(r["theta"]) != 1.0:
            sys.exit(f"plot_choice.py: {path}: theta = {r['theta']}: a ridge along theta = 1 was expected")
    return ([float(r["log10_rho"]) for r in rows], [float(r["fitness"]) for r in rows],
            [float(r["ci_low"]) for r in rows], [float(r["ci_high"]) for r in rows])


def parse_marks(args):
    marks = []
    for a in args:
        value, _, label = a[len("--mark="):].partition(":")
        try:
            rho = float(value)
        except ValueError:
            rho = float("nan")
        if not math.isfinite(rho) or rho <= 0:
            sys.exit(f"plot_choice.py: {a}: RHO must be a number > 0, then ':' and a label")
        marks.append((rho, label or f"ρ = {rho:g}"))
    return marks


def main():
    marks = parse_marks([a for a in sys.argv if a.startswith("--mark=")])
    args = [a for a in sys.argv[1:] if not a.startswith("--mark=")]
    if len(args) != 2:
        sys.exit(__doc__)
    folder, out = args
    found = {}
    for name in sorted(os.listdir(folder)):
        m = NAME.match(name)
        if m:
            found[(m.group(1), float(m.group(2)), m.group(3))] = os.path.join(folder, name)
    if not found:
        sys.exit(f"plot_choice.py: {folder}: no SIM_qQ_EPISODE.csv ridges")
    quorums = sorted({q for _, q, _ in found})
    colours = plt.cm.viridis([i / max(1, len(quorums) - 1) * 0.9 for i in range(len(quorums))])
    fig, axes = plt.subplots(len(SIMULATORS), len(EPISODES), figsize=(13, 7), sharex=True, sharey=True)
    missing = []
    for row, sim in enumerate(SIMULATORS):
        for col, episode in enumerate(EPISODES):
            ax = axes[row][col]
            for colour, q in zip(colours, quorums):
                path = found.get((sim, q, episode))
                if path is None:
                    missing.append(f"{sim}_q{q:g}_{episode}")
                    continue
                x, y, lo, hi = ridge(path)
                ax.fill_between(x, lo, hi, color=colour, alpha=0.12, lw=0)
                ax.plot(x, y, "-", color=colour, lw=1.5, label=f"quorum {q:g}")
                best = max(range(len(y)), key=lambda k: y[k])
                ax.plot(x[best], y[best], "o", color=colour, ms=4)
            for rho, label in marks:
                ax.axvline(math.log10(rho), color="tab:purple", ls="--", lw=1)
                if row == 0 and col == len(EPISODES) - 1:  # the first panel holds the legend
                    ax.annotate(label, (math.log10(rho), 0.58), color="tab:purple", rotation=90, ha="right",
                                va="top", fontsize=8)
            ax.axvline(math.log10(600), color="tab:red", ls=":", lw=1)
            ax.set_title(f"{sim} readings, episode = {episode}", fontsize=10)
            ax.set_xlim(0, 9)
            ax.set_ylim(0, 0.6)
            ax.grid(alpha=0.3)
            if row == len(SIMULATORS) - 1:
                ax.set_xlabel("log10 ρ")
            if col == 0:
                ax.set_ylabel("fitness (95% CI)")
    # The legend in the first panel that has lines (a quorum's colour is the same in every panel).
    for ax in (a for row_axes in axes for a in row_axes):
        if ax.get_legend_handles_labels()[0]:
            ax.legend(loc="upper left", fontsize=8)
            break
    fig.suptitle("Paper protocol fitness along θ = 1 by reading of \"a collective choice\" "
                 "(dot: each ridge's maximum; red dotted: the paper's ρ = 600)", fontsize=11)
    fig.tight_layout()
    tmp = out + ".tmp.png"
    fig.savefig(tmp, dpi=110)
    os.replace(tmp, out)
    if missing:
        print("plot_choice.py: not drawn (no file):", ", ".join(missing), file=sys.stderr)
    print("wrote", out)


if __name__ == "__main__":
    main()
