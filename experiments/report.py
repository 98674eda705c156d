#!/usr/bin/python3
"""One self-contained HTML report page for a swarmtune run folder.

    /usr/bin/python3 experiments/report.py RUN_DIR [--out FILE] [--landscape CSV] [--replay HTML]

RUN_DIR is one of (told apart by the files in it):
  evolve     config.toml, generations.csv, evaluations.jsonl (or only evaluations.jsonl.gz) and,
             once the run has finished, best.json: the settings, the answer with its hall of fame,
             best and mean fitness per generation, the population in the (θ, log10 ρ) plane (a 2-D
             density beyond 100 generations), each gene over the generations, the held-out stage,
             and a link to the answer's replay (RUN_DIR/replay.html or --replay);
  refine     evaluations.csv, best.json, protocol.toml: settings, answer, fitness per evaluation and
             where the evaluations went;
  compare    compare.json, curve.csv, table.csv, tests.csv, runs.csv, table.txt: settings, each
             optimiser's held-out best-so-far against the simulations used (median, IQR band),
             where the runs ended, the results table and the paired tests;
  landscape  a folder holding landscape.csv (or one NAME.csv beside its NAME.csv.meta.json), or the
             CSV itself: the fitness heat map over (θ, log10 ρ) with its maximum marked, and the
             meta.json settings.
--landscape CSV draws a landscape behind the (θ, log10 ρ) charts of an evolve, refine or compare
folder.

Writes RUN_DIR/report.html (for a CSV given directly: report.html beside landscape.csv, or
NAME.report.html beside NAME.csv), or --out FILE, atomically (a temporary file in the same
folder, then renamed). The page embeds plotly.js once, from Debian's python3-plotly, and loads
nothing from the network. Each chart's numbers are also in a <script type="application/json"
id="data-NAME"> block and the headline answer in elements id="answer-theta", "answer-rho",
"answer-fitness" (data-value holds the exact number), so a test can check them.

A missing or damaged file (not a run folder, a CSV without a needed column, bad JSON) ends the
script with one line on stderr naming the file and what is wrong, exit status 2, and no page.
Needs /usr/bin/python3 with numpy and plotly (python3-numpy, python3-plotly).
"""

import argparse
import csv
import gzip
import html
import json
import math
import os
import sys
import tempfile
import tomllib
import urllib.parse
import zlib

import numpy as np
import plotly
import plotly.graph_objects as go
import plotly.io
import plotly.offline
from plotly.subplots import make_subplots

PAPER_THETA, PAPER_RHO = 1.0, 600.0  # the paper's controller (Campo et al. 2011)
MAX_POINTS = 20_000  # evaluations drawn as markers; more are subsampled, evenly spaced
DENSITY_GENERATIONS = 100  # beyond this many generations the population is drawn as a density
DENSITY_BINS = 60  # cells per axis of the population's 2-D density
FITNESS_LABEL = "fitness  n·(1−s/T)·(d/T)·c"
THETA_LABEL = "θ  (dimensionless; Q = θ/(1 + ρD²))"
LOG_RHO_LABEL = "log10 ρ  (ρ dimensionless)"
TRAINING_SIMS_LABEL = "training simulations"
COLOURS = ["#1f77b4", "#d62728", "#2ca02c", "#ff7f0e", "#9467bd", "#8c564b", "#e377c2",
           "#7f7f7f", "#bcbd22", "#17becf"]
CSV_ERRORS = (csv.Error, UnicodeDecodeError)
MAXIMUM_MARKER = dict(symbol="star", size=18, color="white", line=dict(color="black", width=1.5))


class ReportError(Exception):
    """What ends the script: one line, the file and what is wrong with it."""


def fail(path, what):
    raise ReportError(f"{path}: {what}")


# ---------------------------------------------------------------------------------------------
# Reading the run's files: every check names the file (and line, column) it refuses.


def read_text(path):
    try:
        with open(path, encoding="utf-8") as f:
            return f.read()
    except FileNotFoundError:
        fail(path, "missing")
    except (OSError, UnicodeDecodeError) as e:
        fail(path, f"cannot be read ({e})")


def read_json(path, kind=dict):
    text = read_text(path)
    try:
        value = json.loads(text)
    except json.JSONDecodeError as e:
        fail(path, f"not valid JSON ({e.msg} at line {e.lineno}, column {e.colno})")
    if not isinstance(value, kind):
        fail(path, f"holds a JSON {type(value).__name__}, not an object")
    return value


def read_toml(path):
    """The file's text (shown verbatim) and its parsed tables."""
    text = read_text(path)
    try:
        return text, tomllib.loads(text)
    except tomllib.TOMLDecodeError as e:
        fail(path, f"not valid TOML ({e})")


def read_csv(path, needed):
    """Rows of a CSV as dicts of strings, refused unless the header has every needed column."""
    try:
        with open(path, newline="", encoding="utf-8") as f:
            reader = csv.DictReader(f)
            header = reader.fieldnames or []
            missing = [c for c in needed if c not in header]
            if not header:
                fail(path, "empty (no header line)")
            if missing:
                fail(path, f"no column {', '.join(repr(c) for c in missing)} "
                           f"(the header is {','.join(header)})")
            rows = list(reader)
    except FileNotFoundError:
        fail(path, "missing")
    except CSV_ERRORS as e:
        fail(path, f"not a readable CSV ({e})")
    for k, row in enumerate(rows):
        if None in row or any(v is None for v in row.values()):
            fail(path, f"line {k + 2}: {len(header)} columns expected")
    return header, rows


def number(row, column, path, line, integer=False):
    text = row[column]
    try:
        value = float(text)
    except ValueError:
        fail(path, f"line {line}: column '{column}' is {text!r}, not a number")
    if integer:
        if not value.is_integer():
            fail(path, f"line {line}: column '{column}' is {text!r}, not a whole number")
        return int(value)
    return value


def columns(rows, names, path, integer=()):
    """The named columns as lists of numbers."""
    return {name: [number(r, name, path, k + 2, name in integer) for k, r in enumerate(rows)]
            for name in names}


def field(obj, key, path, kind=(int, float), where=""):
    """obj[key], refused unless present and of the kind (numbers: int or float, not bool)."""
    if not isinstance(obj, dict) or key not in obj:
        fail(path, f"no '{key}'{where}")
    value = obj[key]
    if isinstance(value, bool) or not isinstance(value, kind):
        fail(path, f"'{key}'{where} is {json.dumps(value)[:40]}, not "
                   f"{'a number' if kind == (int, float) else kind.__name__}")
    return value


def read_evaluations(folder):
    """evaluations.jsonl (or, in a folder committed compressed, evaluations.jsonl.gz): the training
    and held-out lines, and a note when a last line cut by a killed run was left out."""
    path = os.path.join(folder, "evaluations.jsonl")
    if not os.path.exists(path) and os.path.exists(path + ".gz"):
        path += ".gz"
    try:
        opener = gzip.open if path.endswith(".gz") else open
        with opener(path, "rt", encoding="utf-8") as f:
            lines = f.read().split("\n")
    except FileNotFoundError:
        fail(path, "missing (nor evaluations.jsonl.gz)")
    except (OSError, EOFError, zlib.error, UnicodeDecodeError) as e:
        fail(path, f"cannot be read ({e})")
    train, held, note = [], [], ""
    for k, line in enumerate(lines):
        if not line.strip():
            continue
        try:
            e = json.loads(line)
        except json.JSONDecodeError as error:
            if k == len(lines) - 1:  # no newline after it: the run was stopped mid-write
                note = f"the last line of {os.path.basename(path)} is incomplete and left out"
                continue
            fail(path, f"line {k + 1}: not valid JSON ({error.msg})")
        if not isinstance(e, dict):
            fail(path, f"line {k + 1}: not a JSON object")
        where = f" on line {k + 1}"
        for key in ("generation", "theta", "rho", "fitness"):
            field(e, key, path, where=where)
        phase = field(e, "phase", path, str, where)
        if phase == "held_out":
            held.append(e)
        elif phase == "train":
            train.append(e)
    return path, train, held, note


def grid_spec(text, path, key):
    """FROM:TO:POINTS (a landscape's grid along one axis) as (from, to, points)."""
    try:
        lo, hi, n = text.split(":")
        return float(lo), float(hi), int(n)
    except (AttributeError, ValueError):
        fail(path, f"'{key}' is {json.dumps(text)[:40]}, not FROM:TO:POINTS")


def read_landscape(path):
    """A landscape CSV and its meta.json as a grid: the θ × log10 ρ one, or a --slice along two
    named parameters (a log-scale one drawn in gene units, log10 of its column)."""
    meta_path = path + ".meta.json"
    meta = read_json(meta_path) if os.path.exists(meta_path) else None
    axes = [("theta", None), ("rho", None)]  # (parameter, its FROM:TO:POINTS from meta.json)
    if meta is not None and "slice" in meta:
        parts = [p.split("=", 1) for p in str(meta["slice"]).split(",")]
        if len(parts) != 2 or any(len(p) != 2 for p in parts):
            fail(meta_path, f"'slice' is {json.dumps(meta['slice'])[:60]}, not X=FROM:TO:N,Y=FROM:TO:N")
        axes = [(name, grid_spec(spec, meta_path, "slice")) for name, spec in parts]
    elif meta is not None:
        axes = [(name, grid_spec(meta[key], meta_path, key) if key in meta else None)
                for name, key in (("theta", "theta"), ("rho", "log_rho"))]
    column = {name: "log10_rho" if name == "rho" else name for name, _ in axes}
    (x_name, x_spec), (y_name, y_spec) = axes
    _, rows = read_csv(path, ["i", "j", column[x_name], column[y_name], "fitness", "valid"])
    if not rows:
        fail(path, "no grid points yet")
    has_ci = "ci_low" in rows[0] and "ci_high" in rows[0]
    cols = columns(rows, ["i", "j", "valid", column[x_name], column[y_name], "fitness"]
                   + (["ci_low", "ci_high"] if has_ci else []), path, integer=("i", "j", "valid"))
    if min(cols["i"]) < 0 or min(cols["j"]) < 0:
        fail(path, "a negative grid index i or j")
    ni = max(max(cols["i"]) + 1, x_spec[2] if x_spec else 0)
    nj = max(max(cols["j"]) + 1, y_spec[2] if y_spec else 0)
    if ni * nj > 4_000_000:
        fail(path, f"a {ni} × {nj} grid is too large to draw")
    values, labels = [], []
    for name, spec in axes:
        v = list(cols[column[name]])
        label = THETA_LABEL if name == "theta" else LOG_RHO_LABEL if name == "rho" else name
        if name not in ("theta", "rho") and spec and min(v) > 0:
            lo, hi = sorted(spec[:2])
            if abs(math.log10(min(v)) - lo) < 1e-6 and abs(math.log10(max(v)) - hi) < 1e-6 and \
                    abs(min(v) - lo) > 1e-6:  # the slice's range is log10 of the column's
                v, label = [math.log10(t) for t in v], f"log10 {name}"
        values.append(v)
        labels.append(label)
    # Each axis from its points; indices not evaluated yet (a landscape in progress) from meta.json.
    x = [math.nan] * ni if not x_spec else np.linspace(*x_spec[:2], ni).tolist()
    y = [math.nan] * nj if not y_spec else np.linspace(*y_spec[:2], nj).tolist()
    z, ci_low, ci_high = ([[None] * ni for _ in range(nj)] for _ in range(3))
    valid = []
    for k in range(len(rows)):
        i, j = cols["i"][k], cols["j"][k]
        x[i], y[j] = values[0][k], values[1][k]
        if cols["valid"][k] and math.isfinite(cols["fitness"][k]):
            z[j][i] = cols["fitness"][k]
            if has_ci:
                ci_low[j][i], ci_high[j][i] = cols["ci_low"][k], cols["ci_high"][k]
            valid.append(k)
    if not valid:
        fail(path, "no valid grid point")
    top = max(valid, key=lambda k: cols["fitness"][k])
    best = {"i": cols["i"][top], "j": cols["j"][top], "x": values[0][top], "y": values[1][top],
            "fitness": cols["fitness"][top]}
    if has_ci:
        best["ci"] = [cols["ci_low"][top], cols["ci_high"][top]]
    return {"path": path, "meta": meta, "x_name": x_name, "y_name": y_name, "x_label": labels[0],
            "y_label": labels[1], "x": x, "y": y, "z": z, "points": len(rows), "grid": ni * nj,
            "invalid": len(rows) - len(valid), "best": best,
            "ci_low": ci_low if has_ci else None, "ci_high": ci_high if has_ci else None}


# ---------------------------------------------------------------------------------------------
# Small helpers for numbers and HTML.


def clean(value):
    """JSON-ready: numpy to Python, NaN and ±inf to null (JSON has neither)."""
    if isinstance(value, dict):
        return {str(k): clean(v) for k, v in value.items()}
    if isinstance(value, (list, tuple, np.ndarray)):
        return [clean(v) for v in value]
    if isinstance(value, (np.integer,)):
        return int(value)
    if isinstance(value, (float, np.floating)):
        return float(value) if math.isfinite(value) else None
    return value


def script_text(json_text):
    """JSON text made safe as the data of a <script> element: with no '<' in it, it can neither close
    the element ("</script") nor open a comment ("<!--") that would keep the real end tag from
    closing it; '>' and '&' go too, and U+2028/U+2029 (line ends to older JavaScript). Each becomes
    a \\uXXXX escape, which only a JSON string can hold, so the value read back is the same."""
    for ch in "<>&\u2028\u2029":
        json_text = json_text.replace(ch, f"\\u{ord(ch):04x}")
    return json_text


def script_json(value):
    """A value as JSON for a <script> element's data (script_text)."""
    return script_text(json.dumps(clean(value), allow_nan=False, separators=(",", ":")))


def fmt(value, digits=4):
    if value is None:
        return "–"
    if isinstance(value, bool):
        return str(value).lower()
    if isinstance(value, int):
        return str(value)
    if isinstance(value, float):
        if math.isnan(value):
            return "–"
        if math.isinf(value):
            return "∞" if value > 0 else "−∞"
        return f"{value:.{digits}g}"
    return str(value)


def esc(text):
    """Text for an element's content or a quoted attribute value: & < > " ' as references (and a
    file name's bytes that are not UTF-8, held as lone surrogates, as U+FFFD: the page is UTF-8)."""
    return html.escape(str(text).encode("utf-8", "surrogatepass").decode("utf-8", "replace"), quote=True)


def plotly_text(text):
    """Text from the run's files for a chart (a trace name, an axis title): plotly.js reads <b>, <a
    href=...>, <br> and the like in its labels as markup of its own and writes them into the chart's
    SVG, and it turns &amp; &lt; &gt; back into characters, so this shows the text as it is."""
    return None if text is None else html.escape(str(text), quote=False)


def href(url, what):
    """A URL for an href or src: a relative reference (a path, percent-encoded by the caller) or an
    http(s) URL, nothing else: a javascript:, data:, file: or any other scheme is refused, naming
    what the link is for."""
    scheme = urllib.parse.urlsplit(url).scheme
    if url.startswith("//") or any(ord(c) < 0x21 or c in "\\<>\"'`" for c in url) or \
            (scheme and scheme.lower() not in ("http", "https")):
        fail(what, f"link {url!r}: a link on the page must be a relative path or an http(s) URL")
    return esc(url)


def log10(x):
    return math.log10(x) if x > 0 else math.nan


def ci_text(ci):
    """A 95% CI [low, high] as text, or a dash when there is none."""
    ok = isinstance(ci, list) and len(ci) == 2 and all(isinstance(v, (int, float)) for v in ci)
    return f"[{ci[0]:.4f}, {ci[1]:.4f}]" if ok else "–"


def value_span(id_, value, text=None):
    """An element carrying an exact number (data-value) and its rounded text."""
    exact = "" if value is None else repr(float(value))
    return f'<span id="{esc(id_)}" data-value="{esc(exact)}">{esc(text or fmt(value))}</span>'


def cell_html(cell, numbers=True):
    """One table cell. With numbers, a cell holding a number is rounded and right-aligned, its
    exact text kept in the cell's title; otherwise every cell is shown as it is."""
    text = cell if isinstance(cell, str) else fmt(cell, 12)
    if numbers:
        try:
            value = float(text)
        except ValueError:
            return f"<td>{esc(text)}</td>"
        shown = text if text.strip().lstrip("-").isdigit() else fmt(value)
        title = f' title="{esc(text)}"' if shown != text else ""
        return f'<td class="num"{title}>{esc(shown)}</td>'
    return f"<td>{esc(text)}</td>"


def table_html(header, rows, id_=None, numbers=True):
    """An HTML table (scrolling sideways when wider than the page)."""
    attr = f' id="{esc(id_)}"' if id_ else ""
    head = "".join(f"<th>{esc(h)}</th>" for h in header)
    body = "".join("<tr>" + "".join(cell_html(c, numbers) for c in row) + "</tr>" for row in rows)
    return f'<div class="scroll"><table{attr}><thead><tr>{head}</tr></thead><tbody>{body}</tbody></table></div>'


def settings_html(pairs, first="setting"):
    """A two-column table of settings as they are (dicts and lists as compact JSON)."""
    rows = [[key, json.dumps(clean(value), ensure_ascii=False) if isinstance(value, (dict, list)) else value]
            for key, value in pairs]
    return table_html([first, "value"], rows, numbers=False)


def pre(text, id_=None):
    attr = f' id="{esc(id_)}"' if id_ else ""
    return f'<pre class="file"{attr}>{esc(text)}</pre>'


def subsample(n, cap=MAX_POINTS):
    """Indices of at most cap of n items, evenly spaced (every generation keeps its share)."""
    if n <= cap:
        return list(range(n))
    return sorted(set(int(round(k)) for k in np.linspace(0, n - 1, cap)))


class Chart:
    """One plotly chart: its id, heading, caption, figure, and the data it draws (data-NAME)."""

    def __init__(self, name, title, fig, data, caption="", height=520):
        self.name, self.title, self.fig, self.data = name, title, fig, data
        self.caption, self.height = caption, height


def base_layout(fig, x_title, y_title, height, **extra):
    fig.update_layout(template="plotly_white", height=height, margin=dict(l=70, r=30, t=30, b=60),
                      legend=dict(orientation="h", yanchor="top", y=-0.15, x=0),
                      hovermode="closest", **extra)
    fig.update_xaxes(title_text=plotly_text(x_title), showline=True, linecolor="#444", mirror=True, ticks="outside")
    fig.update_yaxes(title_text=plotly_text(y_title), showline=True, linecolor="#444", mirror=True, ticks="outside")
    return fig


def whole_ticks(update, count):
    """Generations are whole numbers: a short run's axis (or colour bar) ticks every one."""
    if count <= 12:
        update(dtick=1, tick0=0)


def landscape_trace(land, colorbar_y=0.5, colorbar_len=1.0, greys=False):
    """A landscape as a heat map trace (the backdrop of a population, or the landscape page)."""
    return go.Heatmap(
        x=land["x"], y=land["y"], z=land["z"], colorscale="Greys" if greys else "Viridis",
        reversescale=greys, opacity=0.75 if greys else 1.0, zsmooth=False, hoverongaps=False,
        colorbar=dict(title=dict(text="fitness<br>(landscape)" if greys else "fitness", side="right"),
                      y=colorbar_y, len=colorbar_len, yanchor="middle", x=1.02),
        hovertemplate="θ %{x:.4g}<br>log10 ρ %{y:.4g}<br>fitness %{z:.4g}<extra>landscape</extra>",
        name="landscape")


def plane_markers(fig, best_theta=None, best_rho=None, label="answer", paper=True):
    """The paper's (1, 600) (unless `paper` is false: a program's run) and the run's answer,
    marked on a (θ, log10 ρ) chart."""
    if paper:
        fig.add_trace(go.Scatter(x=[PAPER_THETA], y=[math.log10(PAPER_RHO)], mode="markers",
                                 marker=dict(symbol="star", size=16, color="red", line=dict(color="black", width=1)),
                                 name="paper (θ = 1, ρ = 600)"))
    if best_theta is not None:
        fig.add_trace(go.Scatter(x=[best_theta], y=[log10(best_rho)], mode="markers",
                                 marker=dict(symbol="x", size=13, color="white", line=dict(color="black", width=2)),
                                 name=f"{label} (θ = {best_theta:.3f}, log10 ρ = {log10(best_rho):.3f})"))


def plane_axes(fig, xs, ys):
    """θ ∈ [0, 1] and log10 ρ ∈ [0, 9] (the paper's box) unless the points reach outside it."""
    xs = [v for v in xs if v is not None and math.isfinite(v)]
    ys = [v for v in ys if v is not None and math.isfinite(v)]
    if xs and -0.02 <= min(xs) and max(xs) <= 1.02:
        fig.update_xaxes(range=[-0.03, 1.03])
    if ys and -0.2 <= min(ys) and max(ys) <= 9.2:
        fig.update_yaxes(range=[-0.3, 9.3])


# ---------------------------------------------------------------------------------------------
# Charts of an evolve folder.


def chart_fitness(gens, best, program=False):
    g = gens["generation"]
    so_far, top = [], -math.inf
    for b in gens["best_fitness"]:
        top = max(top, b) if math.isfinite(b) else top
        so_far.append(top if math.isfinite(top) else math.nan)
    mean, std = gens["mean_fitness"], gens["std_fitness"]
    fig = go.Figure()
    fig.add_trace(go.Scatter(x=g, y=[m + s for m, s in zip(mean, std)], mode="lines", line=dict(width=0),
                             hoverinfo="skip", showlegend=False))
    fig.add_trace(go.Scatter(x=g, y=[m - s for m, s in zip(mean, std)], mode="lines", line=dict(width=0),
                             fill="tonexty", fillcolor="rgba(31,119,180,0.15)", hoverinfo="skip",
                             name="mean ± 1 std"))
    fig.add_trace(go.Scatter(x=g, y=mean, mode="lines", line=dict(color=COLOURS[0], width=1.5),
                             name="mean of the generation (training)"))
    fig.add_trace(go.Scatter(x=g, y=gens["best_fitness"], mode="lines", line=dict(color=COLOURS[1], width=1.2),
                             name="best of the generation (training)"))
    fig.add_trace(go.Scatter(x=g, y=so_far, mode="lines", line=dict(color="darkred", width=2, dash="dash",
                                                                    shape="hv"),
                             name="best so far (training; biased up by the noise)"))
    smooth = None
    if len(g) > DENSITY_GENERATIONS:  # the trend under the generation-to-generation trial noise
        w = max(5, len(g) // 50)
        b = np.asarray(gens["best_fitness"], float)
        smooth = [float(np.nanmean(b[max(0, k - w + 1):k + 1])) for k in range(len(b))]
        fig.add_trace(go.Scatter(x=g, y=smooth, mode="lines", line=dict(color="black", width=2),
                                 name=f"best of the generation, {w}-generation mean"))
    answer = None
    if best is not None:
        lo, hi = best["ci"]
        answer = {"generation": g[-1], "fitness": best["fitness"], "ci": [lo, hi], "trials": best["trials"]}
        fig.add_trace(go.Scatter(x=[g[-1]], y=[best["fitness"]], mode="markers",
                                 marker=dict(color="black", size=9),
                                 error_y=dict(type="data", symmetric=False, array=[hi - best["fitness"]],
                                              arrayminus=[best["fitness"] - lo], color="black", width=6),
                                 name=f"answer, held-out ({best['trials']} {'runs' if program else 'trials'}, "
                                      "95% CI)"))
    base_layout(fig, "generation", PROGRAM_FITNESS_LABEL if program else FITNESS_LABEL, 500)
    whole_ticks(fig.update_xaxes, len(g))
    data = {"generation": g, "best": gens["best_fitness"], "mean": mean, "std": std,
            "best_so_far": so_far, "best_smoothed": smooth, "answer": answer}
    caption = (f"{len(g)} generations; {int(gens['simulations'][-1])} training "
               f"{'runs of the program' if program else 'simulations'} in all. "
               f"Training fitness is measured on each generation's {'seeds' if program else 'trials'}; the "
               f"answer's is measured again on held-out {'seeds' if program else 'trials'}.")
    return Chart("fitness", "Fitness per generation", fig, data, caption)


def population_points(train):
    gen = [e["generation"] for e in train]
    theta = [e["theta"] for e in train]
    lrho = [log10(e["rho"]) for e in train]
    fitness = [e["fitness"] for e in train]
    return gen, theta, lrho, fitness


def density(xs, ys, bins_x=DENSITY_BINS, bins_y=DENSITY_BINS):
    """Counts of points per cell (cells without a point are null, so they stay blank)."""
    xs, ys = np.asarray(xs, float), np.asarray(ys, float)
    keep = np.isfinite(xs) & np.isfinite(ys)
    xs, ys = xs[keep], ys[keep]

    def span(v):
        lo, hi = (float(v.min()), float(v.max())) if len(v) else (0.0, 1.0)
        return (lo - 0.5, hi + 0.5) if hi - lo < 1e-9 else (lo, hi)

    counts, xe, ye = np.histogram2d(xs, ys, bins=[bins_x, bins_y], range=[span(xs), span(ys)])
    z = [[int(c) if c > 0 else None for c in row] for row in counts.T]
    return {"x": ((xe[:-1] + xe[1:]) / 2).tolist(), "y": ((ye[:-1] + ye[1:]) / 2).tolist(),
            "x_edges": xe.tolist(), "y_edges": ye.tolist(), "counts": z, "points": int(keep.sum())}


def density_trace(d, colorscale, colorbar, x_name, y_name, contour=False, **extra):
    """A density drawn on a log colour scale (a few crowded cells would wash out the rest), its
    colour bar labelled in evaluations per cell and its hover showing the count."""
    top = max((c for row in d["counts"] for c in row if c), default=1)
    z = [[math.log10(c) if c else None for c in row] for row in d["counts"]]
    ticks = [10 ** k for k in range(int(math.log10(top)) + 1)]
    bar = dict(title=dict(text="evaluations<br>per cell", side="right"), tickvals=[math.log10(t) for t in ticks],
               ticktext=[str(t) for t in ticks], **colorbar)
    text = [[str(c) if c else "" for c in row] for row in d["counts"]]
    hover = f"{x_name} %{{x:.3f}}<br>{y_name} %{{y:.3f}}<br>%{{text}} evaluations<extra></extra>"
    if contour:
        return go.Contour(x=d["x"], y=d["y"], z=z, contours=dict(coloring="lines"), line=dict(width=1.5),
                          colorscale=colorscale, ncontours=8, colorbar=bar, text=text, hovertemplate=hover,
                          name="population density", **extra)
    return go.Heatmap(x=d["x"], y=d["y"], z=z, colorscale=colorscale, hoverongaps=False, colorbar=bar,
                      text=text, hovertemplate=hover, name="population density", **extra)


def chart_population(train, best, land, paper=True):
    gen, theta, lrho, fitness = population_points(train)
    generations = len(set(gen))
    fig = go.Figure()
    if land is not None:
        fig.add_trace(landscape_trace(land, colorbar_y=0.25, colorbar_len=0.5, greys=True))
    bar = dict(y=0.75 if land is not None else 0.5, len=0.5 if land is not None else 1.0, yanchor="middle", x=1.02)
    if generations > DENSITY_GENERATIONS:
        # Behind a landscape the density is drawn as contour lines, over coarser cells (smoother lines).
        bins = DENSITY_BINS // 2 if land is not None else DENSITY_BINS
        d = density(theta, lrho, bins, bins)
        fig.add_trace(density_trace(d, "Plasma" if land is not None else "Viridis", bar, "θ", "log10 ρ",
                                    contour=land is not None))
        data = {"mode": "density", "evaluations": len(train), "generations": generations, **d}
        caption = (f"{generations} generations, so every one of the {len(train)} training evaluations "
                   f"is counted in a {bins} × {bins} density (log colour scale) instead of drawn as a point.")
    else:
        keep = subsample(len(train))
        fig.add_trace(go.Scatter(
            x=[theta[k] for k in keep], y=[lrho[k] for k in keep], mode="markers",
            marker=dict(color=[gen[k] for k in keep], colorscale="Viridis", opacity=0.8,
                        size=9 if len(keep) <= 500 else 6 if len(keep) <= 5000 else 4,
                        colorbar=dict(title=dict(text="generation", side="right"), **bar,
                                      **(dict(dtick=1, tick0=0) if generations <= 12 else {}))),
            customdata=[[gen[k], fitness[k]] for k in keep],
            hovertemplate="θ %{x:.4f}<br>log10 ρ %{y:.3f}<br>generation %{customdata[0]}"
                          "<br>fitness %{customdata[1]:.4g}<extra></extra>",
            name="genotype evaluated (colour: generation)"))
        data = {"mode": "points", "evaluations": len(train), "drawn": len(keep), "generations": generations,
                "generation": [gen[k] for k in keep], "theta": [theta[k] for k in keep],
                "log10_rho": [lrho[k] for k in keep], "fitness": [fitness[k] for k in keep]}
        caption = f"Every genotype evaluated in training ({len(train)}), coloured by its generation."
        if len(keep) < len(train):
            caption += (f" Drawn: {len(keep)} of the {len(train)} evaluations, evenly spaced through the run "
                        f"(at most {MAX_POINTS}).")
    if land is not None:
        caption += f" Behind it: the landscape {land['path']} (fitness on its own trials)."
        data["landscape"] = land["path"]
    plane_markers(fig, best["theta"] if best else None, best["rho"] if best else None, paper=paper)
    base_layout(fig, THETA_LABEL, LOG_RHO_LABEL, 620)
    plane_axes(fig, theta + ([] if land is None else land["x"]), lrho + ([] if land is None else land["y"]))
    return Chart("population", "The population in the (θ, log10 ρ) plane", fig, data, caption, 620)


def chart_genes(train, paper=True):
    """θ and log10 ρ against the generation: points, or a density for a long run; dashed, the
    paper's θ and ρ (unless `paper` is false: a program's run)."""
    gen, theta, lrho, _ = population_points(train)
    generations = len(set(gen))
    fig = make_subplots(rows=2, cols=1, shared_xaxes=True, vertical_spacing=0.06)
    data = {"evaluations": len(train)}
    refs = ((theta, "theta", PAPER_THETA), (lrho, "log10_rho", math.log10(PAPER_RHO)))
    if generations > DENSITY_GENERATIONS:
        data["mode"] = "density"
        bins_x = min(generations, 250)
        for row, (values, key, _) in enumerate(refs, start=1):
            d = density(gen, values, bins_x=bins_x, bins_y=50)
            fig.add_trace(density_trace(d, "Blues", {}, "generation", "θ" if row == 1 else "log10 ρ",
                                        showscale=row == 1), row=row, col=1)
            data[key] = d
        caption = (f"Each gene's distribution per generation (a density on a log colour scale: {generations} "
                   "generations).")
    else:
        keep = subsample(len(train))
        data.update(mode="points", drawn=len(keep), generation=[gen[k] for k in keep])
        for row, (values, key, _) in enumerate(refs, start=1):
            fig.add_trace(go.Scatter(x=[gen[k] for k in keep], y=[values[k] for k in keep], mode="markers",
                                       marker=dict(size=5, color=COLOURS[0], opacity=0.5), showlegend=False,
                                       name=key), row=row, col=1)
            data[key] = [values[k] for k in keep]
        caption = "Each genotype's genes against its generation."
        if len(keep) < len(train):
            caption += f" Drawn: {len(keep)} of {len(train)} evaluations, evenly spaced."
    for row, (_, _, ref) in enumerate(refs if paper else (), start=1):
        fig.add_hline(y=ref, line=dict(color="red", width=1, dash="dash"), row=row, col=1)
    base_layout(fig, None, None, 560, showlegend=False)
    fig.update_xaxes(title_text="generation", row=2, col=1)
    whole_ticks(fig.update_xaxes, generations)
    fig.update_yaxes(title_text="θ", row=1, col=1)
    fig.update_yaxes(title_text="log10 ρ", row=2, col=1)
    if paper:
        caption += " Dashed: the paper's θ = 1, ρ = 600."
    return Chart("genes", "Each gene over the generations", fig, data, caption, 560)


def chart_held_out(held, best, program=False):
    """Each finalist's training fitness beside its held-out fitness (CI where best.json has it)."""
    held = sorted(held, key=lambda e: -e["fitness"] if math.isfinite(e["fitness"]) else math.inf)
    cis = {}
    for e in (best or {}).get("hall_of_fame", []):
        if isinstance(e, dict) and "ci" in e:
            cis[(e.get("theta"), e.get("rho"))] = e["ci"]
    labels = [f"#{k + 1}<br>θ {e['theta']:.3f}<br>log10 ρ {log10(e['rho']):.2f}" for k, e in enumerate(held)]
    training = [e.get("training_fitness") for e in held]
    training = [float(t) if isinstance(t, (int, float)) and not isinstance(t, bool) else math.nan for t in training]
    held_fit = [e["fitness"] for e in held]
    ci = [cis.get((e["theta"], e["rho"])) for e in held]
    fig = go.Figure()
    fig.add_trace(go.Bar(x=labels, y=training, name="training fitness (the GA's trials)", marker_color="#9ecae1"))
    fig.add_trace(go.Bar(
        x=labels, y=held_fit, name="held-out fitness (95% CI where best.json's hall of fame has it)",
        marker_color=COLOURS[0],
        error_y=dict(type="data", symmetric=False, color="black",
                     array=[(c[1] - f) if c else None for c, f in zip(ci, held_fit)],
                     arrayminus=[(f - c[0]) if c else None for c, f in zip(ci, held_fit)])))
    base_layout(fig, "finalist (ranked by held-out fitness)", PROGRAM_FITNESS_LABEL if program else FITNESS_LABEL, 480,
                barmode="group")
    data = {"theta": [e["theta"] for e in held], "rho": [e["rho"] for e in held],
            "training_fitness": training, "held_out_fitness": held_fit, "ci": ci,
            "simulations": [e.get("simulations") for e in held]}
    gap = [t - h for t, h in zip(training, held_fit) if math.isfinite(t) and math.isfinite(h)]
    caption = (f"The {len(held)} distinct best of the last generation, re-evaluated on held-out "
               f"{'runs of the program' if program else 'trials'}.")
    if gap and np.mean(gap) > 0:
        caption += (f" Training fitness overstates the held-out one by {np.mean(gap):.3f} on average (the best "
                    "of noisy estimates is biased up).")
    elif gap:
        caption += f" Held-out fitness is {-np.mean(gap):.3f} above the training one on average."
    return Chart("held-out", "The held-out stage", fig, data, caption, 480)


# ---------------------------------------------------------------------------------------------
# Charts of a refine, compare and landscape folder.


PROGRAM_FITNESS_LABEL = "fitness (the program's last line)"


def chart_refine_curve(ev, program=False):
    best_so_far, top = [], -math.inf
    for f, v in zip(ev["fitness"], ev["valid"]):
        if v and math.isfinite(f):
            top = max(top, f)
        best_so_far.append(top if math.isfinite(top) else math.nan)
    fig = go.Figure()
    for k, phase in enumerate(dict.fromkeys(ev["phase"])):
        idx = [i for i, p in enumerate(ev["phase"]) if p == phase]
        fig.add_trace(go.Scatter(
            x=[ev["index"][i] for i in idx], y=[ev["fitness"][i] for i in idx], mode="markers",
            marker=dict(size=6, color=COLOURS[k % len(COLOURS)], opacity=0.75),
            customdata=[[ev["cumulative"][i], ev["theta"][i], ev["log10_rho"][i]] for i in idx],
            hovertemplate="evaluation %{x}<br>fitness %{y:.4g}<br>θ %{customdata[1]:.4f}, log10 ρ "
                          "%{customdata[2]:.3f}<br>%{customdata[0]} simulations so far<extra></extra>",
            name=f"evaluation ({phase})"))
    fig.add_trace(go.Scatter(x=ev["index"], y=best_so_far, mode="lines", name="best so far (training)",
                             line=dict(color="darkred", width=2, shape="hv")))
    base_layout(fig, "evaluation (each is --objective-trials runs of the program)" if program
                else "evaluation (each uses the protocol's trials)",
                PROGRAM_FITNESS_LABEL if program else FITNESS_LABEL, 480)
    data = {"index": ev["index"], "phase": ev["phase"], "fitness": ev["fitness"], "valid": ev["valid"],
            "cumulative_simulations": ev["cumulative"], "best_so_far": best_so_far}
    return Chart("refine-curve", "Fitness per evaluation", fig, data,
                 f"{len(ev['index'])} evaluations, {ev['cumulative'][-1] if ev['cumulative'] else 0} simulations.")


def chart_refine_points(ev, best, land, program=False):
    fig = go.Figure()
    if land is not None:
        fig.add_trace(landscape_trace(land, colorbar_y=0.25, colorbar_len=0.5, greys=True))
    keep = subsample(len(ev["index"]))
    fig.add_trace(go.Scatter(
        x=[ev["theta"][k] for k in keep], y=[ev["log10_rho"][k] for k in keep], mode="markers+lines",
        line=dict(width=0.5, color="rgba(0,0,0,0.25)"),
        marker=dict(size=7, color=[ev["index"][k] for k in keep], colorscale="Viridis",
                    colorbar=dict(title=dict(text="evaluation", side="right"), x=1.02,
                                  y=0.75 if land is not None else 0.5, len=0.5 if land is not None else 1.0)),
        name="evaluations, in order"))
    start = best.get("start") if isinstance(best.get("start"), dict) else None
    if start and isinstance(start.get("theta"), (int, float)) and isinstance(start.get("rho"), (int, float)):
        fig.add_trace(go.Scatter(x=[start["theta"]], y=[log10(start["rho"])], mode="markers",
                                 marker=dict(symbol="circle-open", size=14, color="black", line=dict(width=2)),
                                 name="start"))
    plane_markers(fig, best["theta"], best["rho"], paper=not program)
    base_layout(fig, THETA_LABEL, LOG_RHO_LABEL, 600)
    plane_axes(fig, ev["theta"], ev["log10_rho"])
    data = {"theta": [ev["theta"][k] for k in keep], "log10_rho": [ev["log10_rho"][k] for k in keep],
            "index": [ev["index"][k] for k in keep], "drawn": len(keep), "evaluations": len(ev["index"])}
    caption = "Where the evaluations went, coloured by their order."
    if len(keep) < len(ev["index"]):
        caption += f" Drawn: {len(keep)} of {len(ev['index'])}, evenly spaced."
    return Chart("refine-points", "The evaluations in the (θ, log10 ρ) plane", fig, data, caption, 600)


def chart_compare_curve(curve, summary):
    fig = go.Figure()
    data = {"optimisers": {}}
    band = "q1" in curve and "q3" in curve
    for k, name in enumerate(dict.fromkeys(curve["optimiser"])):
        idx = [i for i, o in enumerate(curve["optimiser"]) if o == name]
        x = [curve["simulations"][i] for i in idx]
        med = [curve["median"][i] for i in idx]
        colour = COLOURS[k % len(COLOURS)]
        entry = {"simulations": x, "median": med}
        if band:
            q1, q3 = [curve["q1"][i] for i in idx], [curve["q3"][i] for i in idx]
            r, g, b = (int(colour[p:p + 2], 16) for p in (1, 3, 5))
            fig.add_trace(go.Scatter(x=x + x[::-1], y=q3 + q1[::-1], fill="toself", mode="lines",
                                     line=dict(width=0), fillcolor=f"rgba({r},{g},{b},0.15)", hoverinfo="skip",
                                     legendgroup=name, showlegend=False, name=plotly_text(f"{name} IQR")))
            entry.update(q1=q1, q3=q3)
        if "runs" in curve:
            entry["runs"] = [curve["runs"][i] for i in idx]
        fig.add_trace(go.Scatter(x=x, y=med, mode="lines+markers", line=dict(color=colour, width=2),
                                 legendgroup=name,
                                 name=plotly_text(name + (" (median, IQR band)" if band else " (median)"))))
        data["optimisers"][name] = entry
    land = summary.get("landscape") if isinstance(summary.get("landscape"), dict) else None
    if land and isinstance(land.get("best_fitness"), (int, float)):
        fig.add_hline(y=land["best_fitness"], line=dict(color="grey", dash="dash", width=1),
                      annotation_text=f"landscape best {land['best_fitness']:.3f}", annotation_position="bottom right")
        data["landscape_best"] = land["best_fitness"]
    base_layout(fig, TRAINING_SIMS_LABEL, "held-out " + FITNESS_LABEL, 520)
    caption = (f"Held-out fitness of each run's best-so-far at each checkpoint, over "
               f"{summary.get('repeats', '?')} runs per optimiser ({summary.get('held_out_trials_per_variant', '?')} "
               "held-out trials per variant).")
    return Chart("compare-curve", "Best-so-far against the simulations used", fig, data, caption)


def chart_compare_answers(runs, summary, land):
    final = max(runs["checkpoint"]) if runs["checkpoint"] else 0
    fig = go.Figure()
    if land is not None:
        fig.add_trace(landscape_trace(land, greys=True))
    data = {"checkpoint": final, "optimisers": {}}
    for k, name in enumerate(dict.fromkeys(runs["optimiser"])):
        idx = [i for i, o in enumerate(runs["optimiser"]) if o == name and runs["checkpoint"][i] == final]
        xs, ys = [runs["theta"][i] for i in idx], [runs["log10_rho"][i] for i in idx]
        fig.add_trace(go.Scatter(x=xs, y=ys, mode="markers", name=plotly_text(name),
                                 marker=dict(size=10, color=COLOURS[k % len(COLOURS)], opacity=0.8,
                                             line=dict(color="black", width=0.5))))
        data["optimisers"][name] = {"theta": xs, "log10_rho": ys,
                                    "held_out_fitness": [runs["held_out_fitness"][i] for i in idx]}
    region = summary.get("region") if isinstance(summary.get("region"), dict) else None
    box_x, box_y = [], []
    try:
        box_x = [region["theta"] - region["half_width_theta"], region["theta"] + region["half_width_theta"]]
        box_y = [region["log10_rho"] - region["half_width_log10_rho"],
                 region["log10_rho"] + region["half_width_log10_rho"]]
        fig.add_shape(type="rect", x0=box_x[0], x1=box_x[1], y0=box_y[0], y1=box_y[1],
                      line=dict(color="red", dash="dash"))
        data["region"] = region
    except (TypeError, KeyError):
        pass
    plane_markers(fig)
    base_layout(fig, THETA_LABEL, LOG_RHO_LABEL, 580)
    plane_axes(fig, runs["theta"] + box_x, runs["log10_rho"] + box_y)
    return Chart("compare-answers", "Where the runs ended", fig, data,
                 f"Each run's best-so-far at the last checkpoint ({summary.get('budget', final)} simulations); "
                 "dashed: the region around the paper's (1, 600).", 580)


def chart_landscape(land):
    fig = go.Figure()
    b = land["best"]
    one_column = len(land["x"]) == 1 or len(land["y"]) == 1
    data = {"x_name": land["x_name"], "y_name": land["y_name"], "x": land["x"], "y": land["y"],
            "z": land["z"], "max": b, "points": land["points"], "invalid": land["invalid"]}
    if one_column:  # a ridge (one θ or one ρ): a line, with the 95% CI band
        along_x = len(land["x"]) > 1

        def line(grid):
            return grid[0] if along_x else [row[0] for row in grid]

        axis = land["x"] if along_x else land["y"]
        values = line(land["z"])
        label = land["x_label"] if along_x else land["y_label"]
        if land["ci_low"] is not None:
            lo, hi = line(land["ci_low"]), line(land["ci_high"])
            fig.add_trace(go.Scatter(x=axis + axis[::-1], y=hi + lo[::-1], fill="toself", mode="lines",
                                     line=dict(width=0), fillcolor="rgba(31,119,180,0.2)", hoverinfo="skip",
                                     name="95% CI"))
        fig.add_trace(go.Scatter(x=axis, y=values, mode="lines+markers", line=dict(color=COLOURS[0]),
                                 name="fitness"))
        fig.add_trace(go.Scatter(x=[b["x"] if along_x else b["y"]], y=[b["fitness"]], mode="markers",
                                 marker=MAXIMUM_MARKER, name=f"maximum {b['fitness']:.4g}"))
        base_layout(fig, label, FITNESS_LABEL, 520)
        fixed = land["y"][0] if along_x else land["x"][0]
        caption = f"A ridge: {land['y_label'] if along_x else land['x_label']} fixed at {fixed:.4g}."
    else:
        fig.add_trace(landscape_trace(land))
        fig.add_trace(go.Scatter(x=[b["x"]], y=[b["y"]], mode="markers", marker=MAXIMUM_MARKER,
                                 name=f"maximum: fitness {b['fitness']:.4g} at ({b['x']:.4g}, {b['y']:.4g})"))
        if (land["x_name"], land["y_name"]) == ("theta", "rho"):
            fig.add_trace(go.Scatter(x=[PAPER_THETA], y=[math.log10(PAPER_RHO)], mode="markers",
                                     marker=dict(symbol="circle-open", size=14, color="red", line=dict(width=2)),
                                     name="paper (θ = 1, ρ = 600)"))
        base_layout(fig, land["x_label"], land["y_label"], 620)
        caption = f"{len(land['x'])} × {len(land['y'])} grid."
    if land["points"] < land["grid"]:
        caption += f" {land['points']} of {land['grid']} grid points evaluated so far."
    if land["invalid"]:
        caption += f" {land['invalid']} points are invalid and left blank."
    return Chart("landscape", "The fitness landscape", fig, data, caption, 520 if one_column else 620)


# ---------------------------------------------------------------------------------------------
# One page per folder kind: a Page of blocks, each an HTML string or a Chart.


class Page:
    def __init__(self, kind, title, subtitle, blocks):
        self.kind, self.title, self.subtitle, self.blocks = kind, title, subtitle, blocks


def answer_html(theta, rho, fitness, ci=None, note=""):
    """The headline: θ, ρ and the fitness (with its 95% CI), each number exact in data-value."""
    ci_part = ""
    if ci is not None:
        ci_part = (f', <span id="answer-ci" data-value="{esc(json.dumps(clean(ci)))}">'
                   f"95% CI [{ci[0]:.4f}, {ci[1]:.4f}]</span>")
    return (f'<div class="answer"><div><b>θ</b> = {value_span("answer-theta", theta, f"{theta:.4f}")}</div>'
            f'<div><b>ρ</b> = {value_span("answer-rho", rho, f"{rho:.5g}")} (log10 ρ = {log10(rho):.3f})</div>'
            f'<div><b>fitness</b> = {value_span("answer-fitness", fitness, f"{fitness:.4f}")}{ci_part}</div>'
            f"</div>" + (f"<p>{esc(note)}</p>" if note else ""))


def replay_html(folder, options, theta, rho):
    """A link to the answer's replay (relative to the page), or the command that makes one."""
    path = options.replay or os.path.join(folder, "replay.html")
    if os.path.exists(path):
        relative = os.path.relpath(os.path.abspath(path), os.path.dirname(os.path.abspath(options.out)))
        # As a URL path: every character but the separator and the unreserved ones percent-encoded, so
        # that a file named "javascript:..." (or holding '#', '?', '%') is still a relative link to it.
        url = urllib.parse.quote(relative, safe="/", errors="surrogateescape")
        return (f'<p><a id="replay-link" href="{href(url, path)}">The answer\'s replay</a> ({esc(relative)}): the '
                "robots of one simulation, animated in the browser.</p>")
    command = f"swarmtune simulate --theta {theta!r} --rho {rho!r} --html {os.path.join(folder, 'replay.html')}"
    return ("<p>No replay yet. To watch the answer (on the simulator's built-in Figure 4A scenario), make one "
            f"and run this script again:</p>{pre(command)}")


def read_best_json(path):
    """An evolve run's best.json, with the fields the page shows checked."""
    best = read_json(path)
    for key in ("theta", "rho", "fitness", "trials"):
        field(best, key, path)
    ci = field(best, "ci", path, list)
    if len(ci) != 2 or not all(isinstance(v, (int, float)) and not isinstance(v, bool) for v in ci):
        fail(path, f"'ci' is {json.dumps(ci)[:40]}, not [low, high]")
    hall = best.setdefault("hall_of_fame", [])
    if not isinstance(hall, list):
        fail(path, "'hall_of_fame' is not a list")
    for k, e in enumerate(hall):
        for key in ("theta", "rho", "fitness"):
            field(e, key, path, where=f" in hall_of_fame[{k}]")
    return best


def hall_of_fame_html(hall, program=False):
    """The re-evaluated best; a program's run has no simulator counts (n, s, d, c), only its runs."""
    counts = [] if program else ["n", "s", "d", "c"]
    measures = counts + ["trials", "training_fitness"]
    extra = [k for k in hall[0] if k not in ["theta", "rho", "rho_gene", "fitness", "ci", "n", "s", "d", "c"]
             + measures]
    header = (["rank", "θ", "ρ", "log10 ρ", "held-out fitness", "95% CI"]
              + ([] if program else ["n", "s (s)", "d (s)", "c"])
              + ["runs" if program else "trials", "training fitness"] + extra)
    rows = [[k + 1, e["theta"], e["rho"], log10(e["rho"]), e["fitness"], ci_text(e.get("ci"))]
            + [e.get(key) for key in measures + extra] for k, e in enumerate(hall)]
    return "<h3>Hall of fame</h3>" + table_html(header, rows, id_="hall-of-fame")


def evolve_page(folder, options):
    gens_path = os.path.join(folder, "generations.csv")
    needed = ["generation", "best_fitness", "mean_fitness", "std_fitness", "simulations"]
    _, rows = read_csv(gens_path, needed)
    if not rows:
        fail(gens_path, "no generations yet")
    gens = columns(rows, needed, gens_path, integer=("generation", "simulations"))
    config_text, config = read_toml(os.path.join(folder, "config.toml"))
    evaluations_path, train, held, note = read_evaluations(folder)
    if not train:
        fail(evaluations_path, "no training evaluations")
    best_path = os.path.join(folder, "best.json")
    best = read_best_json(best_path) if os.path.exists(best_path) else None  # none while running

    def table(name):
        return config.get(name) if isinstance(config.get(name), dict) else {}

    ga, run, objective = table("ga"), table("run"), table("objective")
    # evolve --objective-command: the user's program was the objective, not the simulator.
    program = run.get("engine") == "program"
    blocks = ["<h2>The answer</h2>"]
    if program:
        blocks.append(f"<p>The objective was a program: <code>{esc(str(objective.get('command', '?')))}"
                      f"</code> (--objective-command), {esc(str(objective.get('trials', '?')))} run(s) per "
                      "evaluation in training.</p>")
    if best is not None:
        blocks.append(answer_html(best["theta"], best["rho"], best["fitness"], best["ci"],
                                  f"Held-out fitness over {best['trials']} "
                                  f"{'runs of the program' if program else 'trials'}; training fitness "
                                  f"{fmt(best.get('training_fitness'))}."))
        shown = {"theta", "rho", "fitness", "ci", "trials", "training_fitness", "hall_of_fame"}
        blocks.append(settings_html([(k, v) for k, v in best.items() if k not in shown], "best.json"))
        if best["hall_of_fame"]:
            blocks.append(hall_of_fame_html(best["hall_of_fame"], program))
    else:
        blocks.append('<p id="no-answer">No best.json: the run has not finished (generation '
                      f"{gens['generation'][-1]} of {ga.get('generations', '?')} written).</p>")
    blocks += [chart_fitness(gens, best, program), chart_population(train, best, options.landscape, paper=not program),
               chart_genes(train, paper=not program)]
    blocks.append(chart_held_out(held, best, program) if held else
                  "<h2>The held-out stage</h2><p>No held-out lines in the evaluations yet.</p>")
    if best is not None and not program:  # a replay is the simulator's
        blocks += ["<h2>The answer's replay</h2>", replay_html(folder, options, best["theta"], best["rho"])]
    variants = config.get("variants") if isinstance(config.get("variants"), list) else []
    trials = ", ".join(f"{v.get('name', '?')}: {v.get('trials', '?')}" for v in variants if isinstance(v, dict))
    checkpoint = os.path.exists(os.path.join(folder, "checkpoint.json"))
    settings = [("seed", run.get("seed")), ("generations", f"{len(rows)} written of {ga.get('generations', '?')}"),
                ("population", ga.get("population")), ("engine", run.get("engine")),
                ("protocol", config.get("name")), ("training trials per variant", trials or None),
                ("held-out runs per finalist" if program else "held-out trials per variant",
                 ga.get("held_out_trials")),
                ("training runs of the program" if program else "training simulations", gens["simulations"][-1]),
                ("evaluations read", f"{len(train)} training, {len(held)} held-out, from "
                                     f"{os.path.basename(evaluations_path)}"),
                ("checkpoint", "checkpoint.json: --resume continues the run" if checkpoint else "none")]
    blocks += ["<h2>Settings</h2>", settings_html([(k, v) for k, v in settings if v is not None])]
    if note:
        blocks.append(f'<p class="warn">{esc(note)}.</p>')
    blocks += ["<h3>config.toml</h3>", pre(config_text, "config-toml")]
    return Page("evolve", f"GA run {os.path.basename(os.path.abspath(folder))}",
                f"seed {run.get('seed', '?')}, {len(rows)} generations of {ga.get('population', '?')}", blocks)


def refine_page(folder, options):
    best_path = os.path.join(folder, "best.json")
    best = read_json(best_path)
    for key in ("theta", "rho", "fitness"):
        field(best, key, best_path)
    algorithm = field(best, "algorithm", best_path, str)
    ev_path = os.path.join(folder, "evaluations.csv")
    numeric = ["index", "theta", "log10_rho", "fitness", "valid", "cumulative"]
    _, rows = read_csv(ev_path, numeric + ["phase"])
    if not rows:
        fail(ev_path, "no evaluations")
    ev = columns(rows, numeric, ev_path, integer=("index", "valid", "cumulative"))
    ev["phase"] = [r["phase"] for r in rows]
    held = best.get("held_out") if isinstance(best.get("held_out"), dict) else None
    # --objective-command: the objective was the user's program, not the simulator.
    program = best.get("engine") == "program"
    objective = best.get("objective") if isinstance(best.get("objective"), dict) else {}
    blocks = ["<h2>The answer</h2>"]
    if program:
        blocks.append(f"<p>The objective was a program: <code>{html.escape(str(objective.get('command', '?')))}"
                      "</code> (--objective-command).</p>")
    if held is not None:
        ci = field(held, "ci", best_path, list, " in held_out")
        blocks.append(answer_html(best["theta"], best["rho"], best["fitness"], ci,
                                  f"Held-out fitness over {held.get('trials', '?')} "
                                  f"{'runs of the program' if program else 'trials'}; training fitness "
                                  f"{fmt(best.get('training_fitness'))}."))
        variants = [v for v in held.get("variants", []) if isinstance(v, dict)]
        if variants:
            blocks.append(table_html(["variant", "held-out fitness", "95% CI", "n", "s (s)", "d (s)", "c", "trials"],
                                     [[v.get("name"), v.get("fitness"), ci_text(v.get("ci"))]
                                      + [v.get(k) for k in ("n", "s", "d", "c", "trials")] for v in variants]))
    else:
        blocks.append(answer_html(best["theta"], best["rho"], best["fitness"], None,
                                  "Training fitness (no held-out re-evaluation: --held-out-trials 0)."))
    blocks += [chart_refine_curve(ev, program), chart_refine_points(ev, best, options.landscape, program)]
    if not program:  # a replay is the simulator's
        blocks += ["<h2>The answer's replay</h2>", replay_html(folder, options, best["theta"], best["rho"])]
    blocks += ["<h2>Settings</h2>", settings_html([(k, v) for k, v in best.items() if k != "held_out"], "best.json")]
    protocol = os.path.join(folder, "protocol.toml")
    if os.path.exists(protocol):
        blocks += ["<h3>protocol.toml</h3>", pre(read_toml(protocol)[0], "protocol-toml")]
    return Page("refine", f"refine run {os.path.basename(os.path.abspath(folder))}",
                f"{algorithm}, budget {best.get('budget', '?')} simulations, seed {best.get('seed', '?')}", blocks)


def csv_table_html(path, needed, id_):
    """A CSV of the run shown as an HTML table, every column as the file has it."""
    header, rows = read_csv(path, needed)
    return table_html(header, [[r[c] for c in header] for r in rows], id_=id_) if rows else "<p>No rows.</p>"


def compare_page(folder, options):
    summary = read_json(os.path.join(folder, "compare.json"))
    curve_path = os.path.join(folder, "curve.csv")
    header, rows = read_csv(curve_path, ["optimiser", "simulations", "median"])
    if not rows:
        fail(curve_path, "no rows")
    numeric = ["simulations", "median"] + [c for c in ("q1", "q3", "runs") if c in header]
    curve = columns(rows, numeric, curve_path, integer=("simulations", "runs"))
    curve["optimiser"] = [r["optimiser"] for r in rows]
    # The headline: the optimiser whose last checkpoint has the highest median held-out fitness.
    final = {}
    for name, sims, median in zip(curve["optimiser"], curve["simulations"], curve["median"]):
        if name not in final or sims >= final[name][0]:
            final[name] = (sims, median if math.isfinite(median) else -math.inf)
    leader = max(final, key=lambda n: final[n][1])
    sims, median = final[leader]
    blocks = ["<h2>The answer</h2>",
              '<div class="answer"><div><b>highest median held-out fitness</b>: '
              f'<span id="answer-optimiser">{esc(leader)}</span>, '
              f'{value_span("answer-fitness", median, f"{median:.4f}")} at {sims} simulations</div></div>'
              "<p>The paired tests below say whether the optimisers differ beyond the noise.</p>",
              chart_compare_curve(curve, summary)]
    runs_path = os.path.join(folder, "runs.csv")
    if os.path.exists(runs_path):
        needed = ["optimiser", "checkpoint", "theta", "log10_rho", "held_out_fitness"]
        _, run_rows = read_csv(runs_path, needed)
        if run_rows:
            runs = columns(run_rows, needed[1:], runs_path, integer=("checkpoint",))
            runs["optimiser"] = [r["optimiser"] for r in run_rows]
            blocks.append(chart_compare_answers(runs, summary, options.landscape))
    table_path = os.path.join(folder, "table.csv")
    if os.path.exists(table_path):
        blocks += ["<h2>Results table</h2><p>table.csv: each optimiser's final held-out best-so-far (median, "
                   "quartiles), the share within δ of the landscape's best, and the region around (1, 600).</p>",
                   csv_table_html(table_path, ["optimiser", "median"], "results-table")]
    tests_path = os.path.join(folder, "tests.csv")
    if os.path.exists(tests_path):
        blocks += ["<h2>Paired tests</h2><p>tests.csv: paired Wilcoxon signed-rank tests on the final held-out "
                   "values, Holm-corrected over all pairs.</p>",
                   csv_table_html(tests_path, ["optimiser_a", "optimiser_b"], "tests-table")]
    text_path = os.path.join(folder, "table.txt")
    if os.path.exists(text_path):
        blocks += ["<h3>table.txt</h3>", pre(read_text(text_path))]
    blocks += ["<h2>Settings</h2>", settings_html([(k, v) for k, v in summary.items() if k != "table"],
                                                  "compare.json")]
    return Page("compare", f"comparison {os.path.basename(os.path.abspath(folder))}",
                f"{', '.join(final)}; budget {summary.get('budget', '?')} simulations, "
                f"{summary.get('repeats', '?')} repeats, seed {summary.get('seed', '?')}", blocks)


def landscape_page(csv_path, options):
    del options  # a landscape page has no landscape behind it, nor a replay
    land = read_landscape(csv_path)
    b = land["best"]
    blocks = ["<h2>The maximum</h2>"]
    if (land["x_name"], land["y_name"]) == ("theta", "rho"):
        blocks.append(answer_html(b["x"], 10 ** b["y"], b["fitness"], b.get("ci"),
                                  f"The grid's best point (i = {b['i']}, j = {b['j']}); fitness on the "
                                  "landscape's own trials."))
    else:
        blocks.append(f'<div class="answer"><div><b>{esc(land["x_label"])}</b> = {value_span("answer-x", b["x"])}, '
                      f'<b>{esc(land["y_label"])}</b> = {value_span("answer-y", b["y"])}, <b>fitness</b> = '
                      f'{value_span("answer-fitness", b["fitness"])}</div></div>')
    blocks += [chart_landscape(land), "<h2>Settings</h2>"]
    meta = land["meta"]
    if meta is None:
        blocks.append(f"<p>No {esc(os.path.basename(csv_path))}.meta.json beside the CSV.</p>")
    else:
        blocks.append(settings_html([(k, v) for k, v in meta.items() if k != "protocol"], "meta.json"))
        if isinstance(meta.get("protocol"), str):
            blocks.append("<details><summary>the protocol (meta.json's 'protocol')</summary>"
                          f"{pre(meta['protocol'], 'protocol-toml')}</details>")
    meta = meta or {}
    return Page("landscape", f"landscape {os.path.basename(csv_path)}",
                f"{len(land['x'])} × {len(land['y'])} grid, seed {meta.get('seed', '?')}, "
                f"engine {meta.get('engine', '?')}", blocks)


# ---------------------------------------------------------------------------------------------
# Which kind of folder, the page, and writing it.


def detect(path):
    """The folder's kind and the path its page reads from (a landscape: the CSV)."""
    if os.path.isfile(path):
        if path.endswith(".csv"):
            return "landscape", path
        fail(path, "not a run folder nor a landscape CSV")
    if not os.path.isdir(path):
        fail(path, "no such file or folder")

    def has(name):
        return os.path.isfile(os.path.join(path, name))

    if has("compare.json") or has("curve.csv"):
        if not has("compare.json"):
            fail(os.path.join(path, "compare.json"), "missing (curve.csv without it)")
        return "compare", path
    if has("generations.csv"):
        return "evolve", path
    if has("evaluations.csv") and (has("best.json") or has("protocol.toml")):
        return "refine", path
    if has("landscape.csv"):
        return "landscape", os.path.join(path, "landscape.csv")
    grids = sorted(n for n in os.listdir(path) if n.endswith(".csv") and has(n + ".meta.json"))
    if len(grids) == 1:
        return "landscape", os.path.join(path, grids[0])
    if grids:
        fail(path, f"holds {len(grids)} landscapes ({', '.join(grids)}): give one CSV")
    fail(path, "not a swarmtune run folder (no generations.csv, compare.json, evaluations.csv with "
               "best.json, or landscape.csv)")


PAGES = {"evolve": evolve_page, "refine": refine_page, "compare": compare_page, "landscape": landscape_page}

STYLE = """
body { font-family: system-ui, sans-serif; margin: 0 auto; max-width: 1150px; padding: 0 24px 48px;
       color: #222; line-height: 1.4; }
header { border-bottom: 2px solid #444; margin-bottom: 12px; }
h1 { margin: 18px 0 4px; font-size: 1.6em; } h2 { margin-top: 32px; font-size: 1.25em; }
.subtitle { color: #555; margin: 0 0 10px; }
.answer { font-size: 1.2em; background: #f3f6fa; border-left: 4px solid #1f77b4; padding: 8px 14px; }
.answer div { margin: 2px 0; }
table { border-collapse: collapse; margin: 8px 0; font-size: 0.9em; }
th, td { border: 1px solid #ccc; padding: 3px 8px; text-align: left; vertical-align: top; }
th { background: #eee; overflow-wrap: anywhere; }
.scroll { overflow-x: auto; } td.num { text-align: right; font-variant-numeric: tabular-nums; }
pre.file { background: #f7f7f7; border: 1px solid #ddd; padding: 8px; max-height: 420px; overflow: auto;
           font-size: 0.85em; }
.caption { color: #444; font-size: 0.92em; margin: 2px 0 6px; }
.warn { color: #a33; }
footer { margin-top: 40px; color: #666; font-size: 0.85em; border-top: 1px solid #ccc; }
"""


def chart_html(chart):
    figure = script_text(plotly.io.to_json(chart.fig, validate=True, pretty=False))
    target = script_text(json.dumps("chart-" + chart.name))
    return (f'<section class="chart-block" id="section-{esc(chart.name)}"><h2>{esc(chart.title)}</h2>'
            f'<p class="caption">{esc(chart.caption)}</p>'
            f'<div class="chart" id="chart-{esc(chart.name)}" style="height:{chart.height}px"></div>\n'
            f'<script type="application/json" id="data-{esc(chart.name)}">{script_json(chart.data)}</script>\n'
            f"<script>(function () {{ var f = {figure};\n"
            f"Plotly.newPlot({target}, f.data, f.layout, {{responsive: true, displaylogo: false}}); "
            "})();</script></section>")


def render(page, source):
    body = "\n".join(chart_html(b) if isinstance(b, Chart) else b for b in page.blocks)
    charts = " ".join(b.name for b in page.blocks if isinstance(b, Chart))
    what = "file" if os.path.isfile(source) else "folder"
    # plotly.js once, in the head: the charts below call Plotly.newPlot on it.
    return ('<!DOCTYPE html>\n<html lang="en"><head><meta charset="utf-8">'
            f"<title>{esc(page.title)}</title>\n<style>{STYLE}</style>\n"
            f"<script>/* plotly.js, from python3-plotly {plotly.__version__} */\n{plotly.offline.get_plotlyjs()}"
            f'</script>\n</head>\n<body data-kind="{esc(page.kind)}" data-charts="{esc(charts)}">\n'
            f'<header><h1>{esc(page.title)}</h1><p class="subtitle">{esc(page.kind)} {what} {esc(source)}: '
            f"{esc(page.subtitle)}</p></header>\n{body}\n"
            f"<footer><p>Made by experiments/report.py from {esc(source)}. plotly.js is embedded: the page "
            "needs no network. Each chart's numbers are in its data-NAME JSON block.</p></footer>\n"
            "</body></html>\n")


def write_atomically(path, text):
    folder = os.path.dirname(os.path.abspath(path))
    if not os.path.isdir(folder):
        fail(path, "its folder does not exist")
    try:
        fd, tmp = tempfile.mkstemp(dir=folder, prefix=".report-", suffix=".tmp")
    except OSError as e:
        fail(path, f"cannot be written ({e.strerror})")
    try:
        with os.fdopen(fd, "w", encoding="utf-8") as f:
            f.write(text)
            f.flush()
            os.fsync(f.fileno())
        os.chmod(tmp, 0o644)
        os.replace(tmp, path)
    except OSError as e:
        os.unlink(tmp)
        fail(path, f"cannot be written ({e.strerror})")


def default_out(kind, source):
    """RUN_DIR/report.html; for a CSV given itself, report.html beside landscape.csv (NAME.report.html
    beside NAME.csv)."""
    if kind == "landscape" and os.path.isfile(source):
        folder, name = os.path.split(source)
        return os.path.join(folder, "report.html" if name == "landscape.csv" else name[:-4] + ".report.html")
    return os.path.join(source, "report.html")


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0],
                                     epilog="The module docstring says what each kind of folder's page shows.")
    parser.add_argument("run_dir", metavar="RUN_DIR",
                        help="an evolve, refine, compare or landscape folder, or a landscape CSV")
    parser.add_argument("--out", default=None, help="the HTML page (default RUN_DIR/report.html)")
    parser.add_argument("--landscape", default=None, metavar="CSV",
                        help="a θ × log10 ρ landscape drawn behind the population (evolve, refine, compare)")
    parser.add_argument("--replay", default=None, metavar="HTML",
                        help="the answer's replay (`swarmtune simulate --html`) to link; default "
                             "RUN_DIR/replay.html when it exists")
    args = parser.parse_args(argv)
    try:
        kind, source = detect(args.run_dir)
        if args.landscape is not None and kind == "landscape":
            fail(args.landscape, "--landscape is for evolve, refine and compare folders")
        if args.replay is not None and not os.path.isfile(args.replay):
            fail(args.replay, "no such replay page")
        land = read_landscape(args.landscape) if args.landscape is not None else None
        if land is not None and (land["x_name"], land["y_name"]) != ("theta", "rho"):
            fail(args.landscape, f"a slice along {land['x_name']} × {land['y_name']}, not θ × log10 ρ")
        options = argparse.Namespace(out=args.out or default_out(kind, source), replay=args.replay,
                                     landscape=land)
        page = PAGES[kind](source, options)
        write_atomically(options.out, render(page, source))
    except ReportError as e:
        print(f"report.py: {str(e).replace(chr(10), ' ')}", file=sys.stderr)  # one line, always
        return 2
    print(options.out)
    return 0


if __name__ == "__main__":
    sys.exit(main())
