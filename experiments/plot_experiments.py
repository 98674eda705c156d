#!/usr/bin/python3
"""Plots for `swarmtune experiment NAME`: plot_experiments.py NAME DIR writes DIR/NAME.png.

Needs Debian's matplotlib: run with /usr/bin/python3 (the python3 on PATH may lack it).
"""
import csv
import json
import math
import os
import sys
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

COLOURS = {"target": "tab:red", "large": "tab:blue", "small": "tab:green", "outside": "0.5"}
STYLES = {"paper": "-", "ga": "--"}


def rows(path):
    with open(path, newline="") as f:
        return list(csv.DictReader(f))


def num(s):
    return float(s) if s not in ("", "nan", "inf") else (math.inf if s == "inf" else math.nan)


def set_label(r):
    # Our runs; set "paper" is the baseline (θ = 1 with the readings' ρ*, 600 on the present ones),
    # set "ga" the GA's best (--params-from).
    tag = "GA best, " if r["set"] == "ga" else ""
    return f"ours ({tag}θ={num(r['theta']):g}, ρ={num(r['rho']):g})"


def short_label(r):
    """A legend's name for a row's set, from its own θ and ρ (ρ* on the calibrated readings, not 600)."""
    theta, rho = num(r["theta"]), num(r["rho"])
    return (f"GA best (θ = {theta:.2f}, ρ = {rho:.2g})" if r["set"] == "ga"
            else f"θ = {theta:g}, ρ = {rho:.3g}")


def set_title(r, readings=None):
    """The panel's controller, and the readings it ran on when the summary names them (tables
    made before the calibrated readings became the default name none: the present ones)."""
    on = f" on the {readings} readings" if readings else ""
    if r["set"] == "ga":
        return f"the GA's best: θ = {num(r['theta']):g}, ρ = {num(r['rho']):.3g}{on}"
    theta, rho = num(r["theta"]), num(r["rho"])
    whose = "the paper's" if (theta, rho) == (1, 600) else "ρ*" if readings == "calibrated" else "given"
    return f"θ = {theta:g}, ρ = {rho:.5g} ({whose}){on}"


def share_text(res):
    return f"ours: {res['chose_target']}/{res['chose_target'] + res['chose_large'] + res.get('ties', 0)} groups end on the target"


def timecourse(name, d):
    """Figures 4B and 5B: one panel per parameter set, robots on each resource over time."""
    data = rows(d / f"{name}.csv")
    summary = json.loads((d / "summary.json").read_text())
    sets = sorted({r["set"] for r in data}, key=lambda x: x != "paper")
    fig, axes = plt.subplots(1, len(sets), figsize=(5.6 * len(sets), 4.4), sharey=True, squeeze=False)
    ci = summary["ci"].split("%")[0]
    for ax, s in zip(axes[0], sets):
        for series in ("large", "target"):
            sel = [r for r in data if r["set"] == s and r["series"] == series]
            if not sel:
                continue
            t = [num(r["t"]) / 60 for r in sel]
            lo, hi = [num(r["ci_low"]) for r in sel], [num(r["ci_high"]) for r in sel]
            colour = COLOURS[series]
            # Light band with its edges drawn, so two bands stay apart where they overlap.
            ax.fill_between(t, lo, hi, color=colour, alpha=0.12, lw=0, step="post")
            ax.step(t, lo, where="post", color=colour, lw=0.6, alpha=0.7)
            ax.step(t, hi, where="post", color=colour, lw=0.6, alpha=0.7)
            label = "target resource" if series == "target" else "large resource"
            ax.step(t, [num(r["median"]) for r in sel], where="post", color=colour, lw=2, label=f"{label}: median")
        res = summary["results"].get(s, {})
        text = [share_text(res)] if "chose_target" in res else []
        if name == "fig5ab":
            ax.axvline(5, color="k", ls="--", lw=0.8)
            ax.text(5.6, summary["robots"] * 0.5, "target appears (5 min)", fontsize=8, va="center", rotation=90)
            adapt = res.get("adaptation_time_s", {})
            if adapt.get("median") is not None:
                text.append(f"median adaptation {adapt['median']:.0f} s after it appears")
            else:
                text.append(f"never adapts ({adapt.get('never', '?')}/{adapt.get('n', '?')} runs)")
            text.append("paper: the groups switch to the target, 720 s on average")
        else:
            text.append("paper (Fig. 4B): the groups end on the target")
        ax.set_title(set_title([r for r in data if r["set"] == s][0], res.get("readings")) + "\n" + "\n".join(text),
                     fontsize=9)
        ax.set_xlabel("time (min)")
        ax.set_ylim(-0.2, summary["robots"] + 0.3)
        ax.grid(alpha=0.25)
    axes[0][0].set_ylabel("robots on the resource")
    # Below the panels, never over the data.
    handles, labels = axes[0][0].get_legend_handles_labels()
    fig.legend(handles, labels, loc="lower center", ncol=2, fontsize=9, frameon=False)
    letter = "4B" if name == "fig4ab" else "5B"
    # Two lines: one panel is narrower than the one-line title.
    fig.suptitle(f"Figure {letter} in simulation, {summary['trials']} trials, {summary['robots']} robots:\n"
                 f"median and {ci}% CI (lines: the CI's edges)", fontsize=10)
    fig.tight_layout(rect=(0, 0.06, 1, 1))
    return fig


def wilson(k, n, z=1.96):
    """95% Wilson score interval of a binomial share k/n."""
    if n == 0:
        return (0.0, 1.0)
    p = k / n
    centre = (p + z * z / (2 * n)) / (1 + z * z / n)
    half = z * math.sqrt(p * (1 - p) / n + z * z / (4 * n * n)) / (1 + z * z / n)
    return (max(0.0, centre - half), min(1.0, centre + half))


def fig4c(d):
    inset = rows(d / "fig4c_inset.csv")
    main = rows(d / "fig4c_main_summary.csv")
    points = rows(d / "fig4c_main.csv")
    summary = json.loads((d / "summary.json").read_text())
    fig, (a, b, c) = plt.subplots(1, 3, figsize=(16, 4.4))
    for s in sorted({r["set"] for r in inset}, key=lambda x: x != "paper"):
        sel = sorted([r for r in inset if r["set"] == s], key=lambda r: num(r["ratio"]))
        x = [num(r["ratio"]) for r in sel]
        y = [num(r["share"]) for r in sel]
        # Points with their 95% (Wilson) intervals and no line through them: the grid holds ratios
        # a few per cent apart (0.73 and 0.7495), and a line would zig-zag on their trial noise.
        lo, hi = zip(*(wilson(int(r["target"]), int(r["trials"])) for r in sel))
        colour = "k" if s == "paper" else "tab:purple"
        a.errorbar(x, y, yerr=[[max(0.0, yi - l) for yi, l in zip(y, lo)], [max(0.0, h - yi) for yi, h in zip(y, hi)]], fmt="none",
                   ecolor=colour, elinewidth=0.8, capsize=2)
        for xi, yi, r in zip(x, y, sel):
            sig = r["discriminates"] == "1"
            a.plot(xi, yi, "o", color=colour if sig else "white", mec=colour, ms=6)
        a.plot([], [], "o", color=colour, label=short_label(sel[0]))
    a.axhline(0.5, color="0.6", lw=0.8)
    for v in (0.73, 1.73):
        a.axvline(v, color="tab:blue", ls=":", lw=1)
        a.text(v, 0.04, f" paper {v}", color="tab:blue", fontsize=8, rotation=90, va="bottom")
    a.set_xscale("log")
    a.set_xlabel("area of the other resource / area of the target")
    a.set_ylabel("share of trials choosing the target")
    a.set_ylim(-0.02, 1.02)
    tr = summary["settings"]["inset_trials"]
    a.set_title(f"inset: 10 robots, {tr} trials per ratio, 95% CI bars\n"
                "dotted: the paper's thresholds 0.73 and 1.73", fontsize=8)
    a.legend(fontsize=7, loc="lower left", title="filled: discriminates (p < 0.05)", title_fontsize=7)
    for s in sorted({r["set"] for r in main}, key=lambda x: x != "paper"):
        sel = [r for r in main if r["set"] == s]
        x = [int(r["robots"]) for r in sel]
        y = [100 * num(r["min_difference"]) for r in sel]
        b.plot(x, y, "o", color="k" if s == "paper" else "tab:purple", label=set_label(sel[0]))
        fit = summary["results"][s]["main"]["fit_min_difference_vs_robots"]
        if fit["slope"] is not None:
            xs = [min(x), max(x)]
            b.plot(xs, [100 * (fit["intercept"] + fit["slope"] * v) for v in xs], STYLES.get(s, ":"),
                   color="k" if s == "paper" else "tab:purple", label=f"fit, r²={fit['r2']:.2f}")
    b.plot([10, 100], [73, 31], "x", color="tab:blue", ms=9, label="paper: 73% (10), 31% (100)")
    b.set_xlabel("group size")
    b.set_ylabel("minimum area difference for discrimination (%)")
    ratios = summary["settings"]["main_ratios"]
    b.set_title(f"main: Table 1 scaling, {summary['settings']['main_trials']} trials per point,\n"
                f"ratios {', '.join(f'{v:g}' for v in ratios)}", fontsize=8)
    b.set_ylim(bottom=0)
    missing = [s for s in sorted({r["set"] for r in main}) if not any(math.isfinite(num(r["min_difference"]))
                                                                   for r in main if r["set"] == s)]
    if missing:
        b.text(0.5, 0.5, "no threshold for " + " or ".join(short_label(next(r for r in main if r["set"] == s))
                                                            for s in missing) +
               f":\nat no group size is the target chosen\nsignificantly more often at any ratio up to {max(ratios):g}",
               transform=b.transAxes, ha="center", va="center", fontsize=8, color="0.3")
    b.legend(fontsize=8)
    # What is left to see when no threshold exists: the target's share at each ratio and size.
    shown = [v for v in ratios if v in (min(ratios), 1.73, max(ratios))] or ratios
    for s in sorted({r["set"] for r in points}, key=lambda x: x != "paper"):
        for k, v in enumerate(shown):
            sel = sorted([r for r in points if r["set"] == s and abs(num(r["ratio"]) - v) < 1e-9],
                         key=lambda r: int(r["robots"]))
            if not sel:
                continue
            c.plot([int(r["robots"]) for r in sel], [num(r["share"]) for r in sel], "o" + STYLES.get(s, ":"),
                   color=("k" if s == "paper" else "tab:purple"), alpha=1.0 - 0.3 * k, ms=4,
                   mfc="white" if s == "ga" else None,
                   label=f"{short_label(sel[0])}, ratio {v:g}")
    c.axhline(0.5, color="0.6", lw=0.8)
    c.set_ylim(-0.02, 1.02)
    c.set_xlabel("group size")
    c.set_ylabel("share of trials choosing the target")
    c.set_title("main: the target's share against the larger resource", fontsize=8)
    c.legend(fontsize=7)
    fig.tight_layout()
    return fig


def timed(name, d):
    """Figures 4D and 5C: left, the median time per group size (censored medians drawn at the
    cap, open); right, the share of runs that reach the event before the cap, which is what is
    left to compare where most runs never do."""
    data = rows(d / f"{name}.csv")
    summary = json.loads((d / "summary.json").read_text())
    adapt = name == "fig5c"
    fig, (ax, sh) = plt.subplots(1, 2, figsize=(12, 4.4), gridspec_kw={"width_ratios": [1.25, 1]})
    sets = sorted({r["set"] for r in data}, key=lambda x: x != "paper")
    for i, s in enumerate(sets):
        sel = sorted([r for r in data if r["set"] == s], key=lambda r: int(r["robots"]))
        colour = "k" if s == "paper" else "tab:purple"
        dx = (i - (len(sets) - 1) / 2) * 1.2   # side by side, so neither set hides the other
        label = set_label(sel[0])
        drawn = censored_drawn = False   # one legend entry each
        for r in sel:
            n, m, lo, hi, cap = int(r["robots"]) + dx, num(r["median_s"]), num(r["ci_low_s"]), num(r["ci_high_s"]), num(r["cap_s"])
            if math.isfinite(m):
                top = hi if math.isfinite(hi) else cap
                ax.errorbar([n], [m], yerr=[[m - lo], [top - m]], fmt="o", color=colour, capsize=3,
                            label=None if drawn else f"{label}: median, 95% CI")
                drawn = True
                if not math.isfinite(hi):  # the CI's upper rank is censored: open above the cap
                    ax.plot([n], [cap], "^", color=colour, mfc="white", ms=6)
            else:
                ax.plot([n], [cap], "^", color=colour, mfc="white", ms=8,
                        label=None if censored_drawn else f"{label}: median censored (drawn at the cap)")
                censored_drawn = True
        key = "fit_log_median_vs_robots" if adapt else "fit_median_vs_robots"
        fit = summary["results"][s][key]
        if fit["slope"] is not None:
            xs = [int(r["robots"]) for r in sel]
            xs = [min(xs), max(xs)]
            f = (lambda v: math.exp(fit["intercept"] + fit["slope"] * v)) if adapt else (
                lambda v: fit["intercept"] + fit["slope"] * v)
            ax.plot(xs, [f(v) for v in xs], STYLES.get(s, ":"), color=colour,
                    label=f"{label}: fit r²={fit['r2']:.2f}")
        k = [int(r["reached"]) for r in sel]
        n_runs = [int(r["reached"]) + int(r["censored"]) for r in sel]
        share = [a / b for a, b in zip(k, n_runs)]
        ci = [wilson(a, b) for a, b in zip(k, n_runs)]
        sh.errorbar([int(r["robots"]) + dx for r in sel], share,
                    # Wilson's bounds at k = n (or 0) equal the share up to rounding: never below 0.
                    yerr=[[max(0.0, p - c[0]) for p, c in zip(share, ci)], [max(0.0, c[1] - p) for p, c in zip(share, ci)]],
                    fmt="o" + STYLES.get(s, ":"), color=colour, capsize=3, mfc="white" if s == "ga" else colour,
                    label=label)
    if adapt:
        ax.set_yscale("log")
        ax.plot([10, 100], [720, 3.13e6], "x", color="tab:blue", ms=9, label="paper: 720 s (10, mean), 3.13e6 s (100)")
        ax.set_ylabel("median adaptation time after the target appears (s)")
        sh.set_ylabel("share of runs that adapt before the cap (95% CI)")
    else:
        ax.set_ylabel("median decision time (s)")
        sh.set_ylabel("share of runs that decide before the cap (95% CI)")
    ax.set_xlabel("group size")
    sh.set_xlabel("group size")
    sh.set_ylim(-0.02, 1.02)
    sh.legend(fontsize=8)
    ax.set_title(f"{summary['trials']} trials per size, cap {summary['cap']}", fontsize=8)
    sh.set_title("runs that reach the event within the cap", fontsize=8)
    ax.legend(fontsize=7)
    fig.suptitle("Figure 5C in simulation: time to adapt to a target added after the start" if adapt else
                 "Figure 4D in simulation: time until the target first holds most robots", fontsize=10)
    fig.tight_layout()
    return fig


def table1(d):
    """One robot alone in each Table 1 setup: its search share should not depend on the size."""
    data = rows(d / "table1.csv")
    fig, (a, b) = plt.subplots(1, 2, figsize=(11, 4.3))
    sets = sorted({r["set"] for r in data}, key=lambda x: x != "paper")
    for s in sets:
        for setup, colour in (("both", "k"), ("target_only", "tab:red")):
            sel = [r for r in data if r["setup"] == setup and r["set"] == s]
            if not sel:
                continue
            x = [int(r["robots"]) for r in sel]
            tag = "GA best" if s == "ga" else "θ = 1"
            med = [num(r["search_share_median"]) for r in sel]
            a.errorbar(x, med, yerr=[[m - num(r["search_share_ci_low"]) for m, r in zip(med, sel)],
                                     [num(r["search_share_ci_high"]) - m for m, r in zip(med, sel)]],
                       fmt="o" + STYLES.get(s, ":"), color=colour, capsize=3, mfc="white" if s == "ga" else colour,
                       label=f"{setup}, {tag}: median, 95% CI")
            b.plot(x, [num(r["first_find_over_T_median"]) for r in sel], "o" + STYLES.get(s, ":"), color=colour,
                   mfc="white" if s == "ga" else colour, label=f"{setup}, {tag}")
    thetas = ", ".join(f"{'GA best' if s == 'ga' else 'paper'} θ = {num(next(r for r in data if r['set'] == s)['theta']):.4g}"
                       for s in sets)
    fig.suptitle(f"Table 1 scaling, one robot alone ({thetas}; alone, it leaves with probability θ): "
                 "the paper intends the same search share at every size", fontsize=9)
    a.set_ylim(0, 1)
    a.set_xlabel("group size (Table 1 setup; one robot alone)")
    a.set_ylabel("share of the run off every resource")
    a.legend(fontsize=7)
    b.set_xlabel("group size (Table 1 setup; one robot alone)")
    b.set_ylabel("first arrival on a resource / duration (median)")
    b.set_ylim(bottom=0)
    b.legend(fontsize=7)
    fig.tight_layout()
    return fig


def fig1(d):
    path = d / "fig1.csv"
    data = rows(path)
    missing = [k for k in ("radius1_m", "radius2_m", "share_resource1", "ci_low", "ci_high", "robots")
               if not data or k not in data[0]]
    if missing:
        sys.exit(f"plot_experiments.py: error: {path}: no column {', '.join(missing)} (is it experiment fig1's table?)")
    fig, ax = plt.subplots(figsize=(6.5, 4.2))
    for n in sorted({int(r["robots"]) for r in data}):
        g = sorted((r for r in data if int(r["robots"]) == n), key=lambda r: num(r["radius2_m"]) / num(r["radius1_m"]))
        x = [num(r["radius2_m"]) / num(r["radius1_m"]) for r in g]
        y = [num(r["share_resource1"]) for r in g]
        low = [v - num(r["ci_low"]) for v, r in zip(y, g)]
        high = [num(r["ci_high"]) - v for v, r in zip(y, g)]
        ax.errorbar(x, y, yerr=[low, high], fmt="o-", capsize=2, label=f"N = {n}")
    ax.axhline(0.5, color="grey", linewidth=0.8, linestyle=":")
    ax.set_xscale("log")
    ax.set_ylim(-0.02, 1.02)
    ax.set_xlabel("radius of resource 2 / radius of resource 1")
    ax.set_ylabel("share of runs choosing resource 1 (95% CI)")
    ax.set_title("Figure 1: the model's choice between two resources", fontsize=10)
    ax.legend(fontsize=8)
    fig.tight_layout()
    return fig


def target_size(d):
    sys.path.insert(0, str(Path(__file__).resolve().parent))
    import plot_fidelity  # noqa: E402  (the pairwise picture lives there)

    return plot_fidelity.target_size(str(d / "target_size_pairs.csv"), str(d / "target_size.png"))


def plotted_values(fig):
    """What the figure draws, for tests: every line's and every image's numbers, axes by axes
    (NaN as null). Written to $SWARMTUNE_PLOT_VALUES when it is set."""
    def clean(values):
        return [None if not math.isfinite(float(v)) else float(v) for v in values]
    out = {"lines": [], "images": []}
    for i, ax in enumerate(fig.axes):
        for line in ax.get_lines():
            out["lines"].append({"axes": i, "label": str(line.get_label()),
                                 "x": clean(line.get_xdata()), "y": clean(line.get_ydata())})
        for image in ax.get_images():
            out["images"].append({"axes": i, "values": clean(np.ma.filled(image.get_array(), math.nan).ravel())})
    return out


def main():
    if len(sys.argv) != 3:
        sys.exit("usage: plot_experiments.py NAME DIR")
    name, d = sys.argv[1], Path(sys.argv[2])
    if name == "fig4ab":
        fig = timecourse(name, d)
    elif name == "fig5ab":
        fig = timecourse(name, d)
    elif name == "fig4c":
        fig = fig4c(d)
    elif name in ("fig4d", "fig5c"):
        fig = timed(name, d)
    elif name == "table1":
        fig = table1(d)
    elif name == "fig1":
        fig = fig1(d)
    elif name == "target-size":
        fig = target_size(d)
    else:
        sys.exit(f"unknown experiment {name}")
    if name != "target-size":  # plot_fidelity has written that one
        fig.savefig(d / f"{name}.png", dpi=110)
        print(f"wrote {d / (name + '.png')}")
    if os.environ.get("SWARMTUNE_PLOT_VALUES"):
        Path(os.environ["SWARMTUNE_PLOT_VALUES"]).write_text(json.dumps(plotted_values(fig)))


if __name__ == "__main__":
    main()
