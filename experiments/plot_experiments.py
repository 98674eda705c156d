#!/usr/bin/python3
"""Plots for `swarmtune experiment NAME`: plot_experiments.py NAME DIR writes DIR/NAME.png.

Needs Debian's matplotlib: run with /usr/bin/python3 (the python3 on PATH may lack it).
"""
import csv
import json
import math
import sys
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402

COLOURS = {"target": "tab:red", "large": "tab:blue", "small": "tab:green", "outside": "0.5"}
STYLES = {"paper": "-", "ga": "--"}


def rows(path):
    with open(path, newline="") as f:
        return list(csv.DictReader(f))


def num(s):
    return float(s) if s not in ("", "nan", "inf") else (math.inf if s == "inf" else math.nan)


def set_label(r):
    # Our runs; set "paper" is the paper's θ = 1, ρ = 600, set "ga" the GA's best (--params-from).
    tag = "GA best, " if r["set"] == "ga" else ""
    return f"ours ({tag}θ={num(r['theta']):g}, ρ={num(r['rho']):g})"


def timecourse(name, d, title):
    data = rows(d / f"{name}.csv")
    summary = json.loads((d / "summary.json").read_text())
    fig, ax = plt.subplots(figsize=(7, 4.2))
    keys = sorted({(r["set"], r["series"]) for r in data}, key=lambda k: (k[0] != "paper", k[1]))
    for s, series in keys:
        sel = [r for r in data if r["set"] == s and r["series"] == series]
        if series == "outside":
            continue
        t = [num(r["t"]) / 60 for r in sel]
        ls = STYLES.get(s, ":")
        ax.plot(t, [num(r["median"]) for r in sel], ls, color=COLOURS.get(series, "k"),
                label=f"{series} [{set_label(sel[0])}]")
        ax.fill_between(t, [num(r["ci_low"]) for r in sel], [num(r["ci_high"]) for r in sel],
                        color=COLOURS.get(series, "k"), alpha=0.18, lw=0)
    if name == "fig5ab":
        ax.axvline(5, color="k", ls="--", lw=0.8)
    ax.set_xlabel("time (min)")
    ax.set_ylabel("robots on the resource")
    ax.set_title(f"{title}: median and {summary['ci'].split('%')[0]}% CI, {summary['trials']} trials, "
                 f"{summary['robots']} robots", fontsize=9)
    ax.set_ylim(0, summary["robots"])
    ax.legend(fontsize=8)
    fig.tight_layout()
    return fig


def fig4c(d):
    inset = rows(d / "fig4c_inset.csv")
    main = rows(d / "fig4c_main_summary.csv")
    summary = json.loads((d / "summary.json").read_text())
    fig, (a, b) = plt.subplots(1, 2, figsize=(11, 4.2))
    for s in sorted({r["set"] for r in inset}, key=lambda x: x != "paper"):
        sel = sorted([r for r in inset if r["set"] == s], key=lambda r: num(r["ratio"]))
        x = [num(r["ratio"]) for r in sel]
        y = [num(r["share"]) for r in sel]
        a.plot(x, y, STYLES.get(s, ":"), color="k", label=set_label(sel[0]))
        for xi, yi, r in zip(x, y, sel):
            sig = r["discriminates"] == "1"
            a.plot(xi, yi, "o", color="tab:red" if sig else "white", mec="k", ms=6)
    a.axhline(0.5, color="0.6", lw=0.8)
    for v in (0.73, 1.73):
        a.axvline(v, color="tab:blue", ls=":", lw=0.8)
    a.set_xscale("log")
    a.set_xlabel("area of the other resource / area of the target")
    a.set_ylabel("share of trials choosing the target")
    a.set_ylim(-0.02, 1.02)
    tr = summary["settings"]["inset_trials"]
    a.set_title(f"inset: 10 robots, {tr} trials per ratio; filled = target chosen (binomial p<0.05)\n"
                "dotted: the paper's thresholds 0.73 and 1.73", fontsize=8)
    a.legend(fontsize=8)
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
    b.set_title(f"main: Table 1 scaling, {summary['settings']['main_trials']} trials per point, "
                f"ratios {summary['settings']['main_ratios']}", fontsize=8)
    b.set_ylim(bottom=0)
    b.legend(fontsize=8)
    fig.tight_layout()
    return fig


def timed(name, d):
    data = rows(d / f"{name}.csv")
    summary = json.loads((d / "summary.json").read_text())
    adapt = name == "fig5c"
    fig, ax = plt.subplots(figsize=(7, 4.2))
    for s in sorted({r["set"] for r in data}, key=lambda x: x != "paper"):
        sel = sorted([r for r in data if r["set"] == s], key=lambda r: int(r["robots"]))
        colour = "k" if s == "paper" else "tab:purple"
        for r in sel:
            n, m, lo, hi, cap = int(r["robots"]), num(r["median_s"]), num(r["ci_low_s"]), num(r["ci_high_s"]), num(r["cap_s"])
            if math.isfinite(m):
                top = hi if math.isfinite(hi) else cap
                ax.errorbar([n], [m], yerr=[[m - lo], [top - m]], fmt="o", color=colour, capsize=3)
                if not math.isfinite(hi):  # the CI's upper rank is censored: open above the cap
                    ax.plot([n], [cap], "^", color=colour, mfc="white", ms=6)
            else:
                ax.plot([n], [cap], "^", color=colour, mfc="white", ms=8)
        key = "fit_log_median_vs_robots" if adapt else "fit_median_vs_robots"
        fit = summary["results"][s][key]
        if fit["slope"] is not None:
            xs = [int(r["robots"]) for r in sel]
            xs = [min(xs), max(xs)]
            f = (lambda v: math.exp(fit["intercept"] + fit["slope"] * v)) if adapt else (
                lambda v: fit["intercept"] + fit["slope"] * v)
            ax.plot(xs, [f(v) for v in xs], STYLES.get(s, ":"), color=colour,
                    label=f"{set_label(sel[0])}: fit r²={fit['r2']:.2f}")
    if adapt:
        ax.set_yscale("log")
        ax.plot([10, 100], [720, 3.13e6], "x", color="tab:blue", ms=9, label="paper: 720 s (10, mean), 3.13e6 s (100)")
        ax.set_ylabel("median adaptation time after the target appears (s)")
    else:
        ax.set_ylabel("median decision time (s)")
    ax.set_xlabel("group size")
    ax.set_title(f"{summary['trials']} trials per size, cap {summary['cap']}; "
                 "open triangle = median censored (at the cap)", fontsize=8)
    ax.legend(fontsize=8)
    fig.tight_layout()
    return fig


def table1(d):
    data = rows(d / "table1.csv")
    fig, (a, b) = plt.subplots(1, 2, figsize=(11, 4))
    for setup, colour in (("both", "k"), ("target_only", "tab:red")):
        sel = [r for r in data if r["setup"] == setup and r["set"] == "paper"]
        x = [int(r["robots"]) for r in sel]
        a.errorbar(x, [num(r["search_share_median"]) for r in sel],
                   yerr=[[num(r["search_share_median"]) - num(r["search_share_ci_low"]) for r in sel],
                         [num(r["search_share_ci_high"]) - num(r["search_share_median"]) for r in sel]],
                   fmt="o-", color=colour, capsize=3, label=f"{setup}: median, 95% CI")
        a.plot(x, [num(r["search_share_mean"]) for r in sel], "s:", color=colour, mfc="white", label=f"{setup}: mean")
        b.plot(x, [num(r["first_find_over_T_median"]) for r in sel], "o-", color=colour, label=setup)
    a.set_ylim(0, 1)
    a.set_xlabel("group size (Table 1 setup; one robot alone)")
    a.set_ylabel("share of the run off every resource")
    a.legend(fontsize=8)
    b.set_xlabel("group size (Table 1 setup; one robot alone)")
    b.set_ylabel("first arrival on a resource / duration (median)")
    b.set_ylim(bottom=0)
    b.legend(fontsize=8)
    fig.tight_layout()
    return fig


def fig1(d):
    data = rows(d / "fig1.csv")
    fig, ax = plt.subplots(figsize=(6, 4))
    keys = [k for k in data[0].keys()]
    xk = "ratio" if "ratio" in keys else keys[0]
    yk = "share1" if "share1" in keys else keys[1]
    ax.plot([num(r[xk]) for r in data], [num(r[yk]) for r in data], "o-")
    ax.set_xscale("log")
    ax.set_xlabel("r2 / r1")
    ax.set_ylabel("share choosing resource 1")
    fig.tight_layout()
    return fig


def main():
    if len(sys.argv) != 3:
        sys.exit("usage: plot_experiments.py NAME DIR")
    name, d = sys.argv[1], Path(sys.argv[2])
    if name == "fig4ab":
        fig = timecourse(name, d, "Figure 4B (simulation)")
    elif name == "fig5ab":
        fig = timecourse(name, d, "Figure 5B (simulation)")
    elif name == "fig4c":
        fig = fig4c(d)
    elif name in ("fig4d", "fig5c"):
        fig = timed(name, d)
    elif name == "table1":
        fig = table1(d)
    elif name == "fig1":
        fig = fig1(d)
    else:
        sys.exit(f"unknown experiment {name}")
    fig.savefig(d / f"{name}.png", dpi=110)
    print(f"wrote {d / (name + '.png')}")


if __name__ == "__main__":
    main()
