#!/usr/bin/python3
"""One self-contained HTML report page for a swarmtune run folder.

    /usr/bin/python3 experiments/report.py RUN_DIR [--out FILE] [--landscape CSV] [--replay HTML]
                                           [--axes NAME,NAME]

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

A program's run (evolve, refine or compare --objective-command PROG --space SPACE.toml; engine
"program" in config.toml, best.json or compare.json) is its space's problem, and its page speaks
the space's names only: the answer as a table of the parameters (name, value, type, range or
choices; a categorical's value as its text; id "answer-parameter-NAME", data-value the exact
value), the hall of fame and held-out stage by name, the points drawn over two parameters
(--axes NAME,NAME; default the space's first two numeric ones, its categorical ones after them
where it has fewer), each parameter over the generations, and a fitness axis titled "fitness".
A log-scaled parameter is drawn on a log axis (in a density of a long run: log10 of it), a
categorical one at its choices' positions; one --axes NAME, or a space of one parameter, draws
fitness against that parameter instead of a plane. The space is config.toml's [[parameters]]
(evolve), the --space file's text the run recorded (best.json's or refine.json's objective.space
for refine, compare-settings.json's for compare) or, when none was recorded, the parameter
columns of evaluations.csv or runs.csv (each a real on a linear axis, or a categorical where a
value is not a number). Nothing of the paper's controller is on such a page: config.toml is shown
without the GA's keys for the paper's gene, which a program's space does not use. --axes is for a
program's run only, and --landscape (the simulator's grid) for the paper's only. A Python
callable's run (swarmtune.optimize(..., out=DIR) or AskTell.write(DIR): a refine folder whose
best.json has engine "python") is drawn as a program's refine, its values fn's own: the best so
far is the lowest where best.json's direction is "minimize".

Writes RUN_DIR/report.html (for a CSV given directly: report.html beside landscape.csv, or
NAME.report.html beside NAME.csv), or --out FILE, atomically (a temporary file in the same
folder, then renamed). The page embeds plotly.js once, from Debian's python3-plotly, and loads
nothing from the network. Each chart's numbers are also in a <script type="application/json"
id="data-NAME"> block and the headline answer in elements id="answer-theta", "answer-rho",
"answer-fitness" (data-value holds the exact number), so a test can check them.

A missing or damaged file (not a run folder, a CSV without a needed column, bad JSON, a space's
parameter with a bad type, scale or range, a categorical given a log scale) or a bad option (an
--axes name not in the space, the same name twice, --axes for the paper's run) ends the script
with one line on stderr, "report.py: FILE: ...", naming the file, the value and what is allowed,
exit status 2, and no page.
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


def bounded(obj, key, path, lo=-math.inf, hi=math.inf, where="", low_open=False):
    """field(obj, key) as a finite number in [lo, hi] ((lo, hi] with low_open): what the command
    that wrote the file can write there; anything else is a damaged file, refused naming it."""
    value = field(obj, key, path, where=where)
    if not math.isfinite(value) or value > hi or value < lo or (low_open and value == lo):
        allowed = "a finite number" + (f" in {'(' if low_open else '['}{lo:g}, {hi:g}]"
                                       if math.isfinite(lo) or math.isfinite(hi) else "")
        fail(path, f"'{key}'{where} is {json.dumps(value)[:40]}: not {allowed}, which no run writes")
    return value


def read_evaluations(folder, space=None):
    """evaluations.jsonl (or, in a folder committed compressed, evaluations.jsonl.gz): the training
    and held-out lines, and a note when a last line cut by a killed run was left out. Each line has
    θ and ρ, or, with a program's space, each of its parameters by name (check_value)."""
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
        for key in ("generation", "fitness") if space else ("generation", "theta", "rho", "fitness"):
            field(e, key, path, where=where)
        for p in space.parameters if space else ():
            if p.name not in e:
                fail(path, f"no '{p.name}'{where} (a parameter of the space in {space.source})")
            check_value(p, e[p.name], path, where)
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


def plane_markers(fig, best_theta=None, best_rho=None, label="answer"):
    """The paper's (1, 600) and the run's answer, marked on a (θ, log10 ρ) chart."""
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


def chart_fitness(gens, best, program=False, minimize=False):
    """`minimize`: a program run with --minimize, whose best is its lowest value."""
    g = gens["generation"]
    so_far, top = [], math.inf if minimize else -math.inf
    for b in gens["best_fitness"]:
        top = (min(top, b) if minimize else max(top, b)) if math.isfinite(b) else top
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
                             name=f"best so far (training; biased {'down' if minimize else 'up'} by the noise)"))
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
               f"Training fitness{' (the program' + chr(39) + 's last line)' if program else ''} is measured on "
               f"each generation's {'seeds' if program else 'trials'}; the "
               f"answer's is measured again on held-out {'seeds' if program else 'trials'}.")
    return Chart("fitness", "Fitness per generation", fig, data, caption)


def population_points(train):
    gen = [e["generation"] for e in train]
    theta = [e["theta"] for e in train]
    lrho = [log10(e["rho"]) for e in train]
    fitness = [e["fitness"] for e in train]
    return gen, theta, lrho, fitness


def density(xs, ys, bins_x=DENSITY_BINS, bins_y=DENSITY_BINS, spans=(None, None)):
    """Counts of points per cell (cells without a point are null, so they stay blank). Each axis
    spans its values, or spans[axis] = ((low, high), bins) (a categorical's cells on its choices)."""
    xs, ys = np.asarray(xs, float), np.asarray(ys, float)
    keep = np.isfinite(xs) & np.isfinite(ys)
    xs, ys = xs[keep], ys[keep]

    def span(v):
        lo, hi = (float(v.min()), float(v.max())) if len(v) else (0.0, 1.0)
        return (lo - 0.5, hi + 0.5) if hi - lo < 1e-9 else (lo, hi)

    (range_x, bins_x), (range_y, bins_y) = (given or (span(v), bins)
                                            for given, v, bins in zip(spans, (xs, ys), (bins_x, bins_y)))
    counts, xe, ye = np.histogram2d(xs, ys, bins=[bins_x, bins_y], range=[range_x, range_y])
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


def chart_population(train, best, land):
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
    plane_markers(fig, best["theta"] if best else None, best["rho"] if best else None)
    base_layout(fig, THETA_LABEL, LOG_RHO_LABEL, 620)
    plane_axes(fig, theta + ([] if land is None else land["x"]), lrho + ([] if land is None else land["y"]))
    return Chart("population", "The population in the (θ, log10 ρ) plane", fig, data, caption, 620)


def chart_genes(train):
    """θ and log10 ρ against the generation: points, or a density for a long run; dashed, the
    paper's θ and ρ."""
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
    for row, (_, _, ref) in enumerate(refs, start=1):
        fig.add_hline(y=ref, line=dict(color="red", width=1, dash="dash"), row=row, col=1)
    base_layout(fig, None, None, 560, showlegend=False)
    fig.update_xaxes(title_text="generation", row=2, col=1)
    whole_ticks(fig.update_xaxes, generations)
    fig.update_yaxes(title_text="θ", row=1, col=1)
    fig.update_yaxes(title_text="log10 ρ", row=2, col=1)
    caption += " Dashed: the paper's θ = 1, ρ = 600."
    return Chart("genes", "Each gene over the generations", fig, data, caption, 560)


def ci_error_bars(ci, values):
    """plotly's error bars from each value's [low, high] interval (none where there is none)."""
    return dict(type="data", symmetric=False, color="black",
                array=[(c[1] - f) if c else None for c, f in zip(ci, values)],
                arrayminus=[(f - c[0]) if c else None for c, f in zip(ci, values)])


def held_out_caption(training, held_fit, first):
    """`first`, then how far the finalists' training fitness overstates (or understates) the held-out one."""
    gap = [t - h for t, h in zip(training, held_fit) if math.isfinite(t) and math.isfinite(h)]
    if gap and np.mean(gap) > 0:
        return first + (f" Training fitness overstates the held-out one by {np.mean(gap):.3f} on average (the "
                        "best of noisy estimates is biased up).")
    if gap:
        return first + f" Held-out fitness is {-np.mean(gap):.3f} above the training one on average."
    return first


def chart_held_out(held, best):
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
        error_y=ci_error_bars(ci, held_fit)))
    base_layout(fig, "finalist (ranked by held-out fitness)", FITNESS_LABEL, 480, barmode="group")
    data = {"theta": [e["theta"] for e in held], "rho": [e["rho"] for e in held],
            "training_fitness": training, "held_out_fitness": held_fit, "ci": ci,
            "simulations": [e.get("simulations") for e in held]}
    caption = held_out_caption(training, held_fit, f"The {len(held)} distinct best of the last generation, "
                                                   "re-evaluated on held-out trials.")
    return Chart("held-out", "The held-out stage", fig, data, caption, 480)


# ---------------------------------------------------------------------------------------------
# Charts of a refine, compare and landscape folder.


PROGRAM_FITNESS_LABEL = "fitness"  # a program's fitness is its own number: no formula


def chart_refine_curve(ev, program=False, space=None, minimize=False, x_title=None):
    """Each evaluation's fitness, by phase, and the best so far (the lowest when `minimize`: a
    program's or a Python callable's run with direction "minimize"); a program's hover shows its
    space's parameters (`space`)."""
    best_so_far, top = [], math.inf if minimize else -math.inf
    for f, v in zip(ev["fitness"], ev["valid"]):
        if v and math.isfinite(f):
            top = min(top, f) if minimize else max(top, f)
        best_so_far.append(top if math.isfinite(top) else math.nan)
    fig = go.Figure()
    for k, phase in enumerate(dict.fromkeys(ev["phase"])):
        idx = [i for i, p in enumerate(ev["phase"]) if p == phase]
        if space is not None:
            hover = dict(text=[point_hover(space, {n: v[i] for n, v in ev["values"].items()},
                                           (("runs so far", ev["cumulative"][i]),)) for i in idx],
                         hovertemplate="evaluation %{x}<br>fitness %{y:.4g}<br>%{text}<extra></extra>")
        else:
            hover = dict(customdata=[[ev["cumulative"][i], ev["theta"][i], ev["log10_rho"][i]] for i in idx],
                         hovertemplate="evaluation %{x}<br>fitness %{y:.4g}<br>θ %{customdata[1]:.4f}, log10 ρ "
                                       "%{customdata[2]:.3f}<br>%{customdata[0]} simulations so far<extra></extra>")
        fig.add_trace(go.Scatter(
            x=[ev["index"][i] for i in idx], y=[ev["fitness"][i] for i in idx], mode="markers",
            marker=dict(size=6, color=COLOURS[k % len(COLOURS)], opacity=0.75), **hover,
            name=f"evaluation ({phase})"))
    fig.add_trace(go.Scatter(x=ev["index"], y=best_so_far, mode="lines", name="best so far (training)",
                             line=dict(color="darkred", width=2, shape="hv")))
    base_layout(fig, x_title or ("evaluation (each is --objective-trials runs of the program)" if program
                                 else "evaluation (each uses the protocol's trials)"),
                PROGRAM_FITNESS_LABEL if program else FITNESS_LABEL, 480)
    data = {"index": ev["index"], "phase": ev["phase"], "fitness": ev["fitness"], "valid": ev["valid"],
            "cumulative_simulations": ev["cumulative"], "best_so_far": best_so_far}
    return Chart("refine-curve", "Fitness per evaluation", fig, data,
                 f"{len(ev['index'])} evaluations, {ev['cumulative'][-1] if ev['cumulative'] else 0} simulations.")


def chart_refine_points(ev, best, land):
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
    plane_markers(fig, best["theta"], best["rho"])
    base_layout(fig, THETA_LABEL, LOG_RHO_LABEL, 600)
    plane_axes(fig, ev["theta"], ev["log10_rho"])
    data = {"theta": [ev["theta"][k] for k in keep], "log10_rho": [ev["log10_rho"][k] for k in keep],
            "index": [ev["index"][k] for k in keep], "drawn": len(keep), "evaluations": len(ev["index"])}
    caption = "Where the evaluations went, coloured by their order."
    if len(keep) < len(ev["index"]):
        caption += f" Drawn: {len(keep)} of {len(ev['index'])}, evenly spaced."
    return Chart("refine-points", "The evaluations in the (θ, log10 ρ) plane", fig, data, caption, 600)


def chart_compare_curve(curve, summary, program=False):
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
    base_layout(fig, "training runs of the program" if program else TRAINING_SIMS_LABEL,
                "held-out " + (PROGRAM_FITNESS_LABEL if program else FITNESS_LABEL), 520)
    held = summary.get("held_out_trials_per_variant", "?")
    caption = (f"Held-out fitness of each run's best-so-far at each checkpoint, over "
               f"{summary.get('repeats', '?')} runs per optimiser ("
               + (f"{held} held-out runs of the program)." if program else f"{held} held-out trials per variant)."))
    return Chart("compare-curve", "Best-so-far against the " + ("runs of the program" if program else "simulations")
                 + " used", fig, data, caption)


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
# A program's run (--objective-command): the problem is the program's own space, so its pages
# speak of its parameters by their names, and nothing of the paper's controller.


PARAMETER_TYPES = ("real", "integer", "categorical")
SCALES = ("linear", "log")
# config.toml's keys for the paper's controller gene: a program's run writes them too, but its
# space does not use them, so its page leaves them out of the file it shows.
PAPER_GA_KEYS = ("sigma_theta", "sigma_rho_gene", "rho_encoding")
PAPER_GA_TABLES = ("ga.bounds",)


class Parameter:
    """One parameter of a program's space: its name, type, scale and range (or a categorical's
    choices, in their order)."""

    def __init__(self, name, type_, scale="linear", lo=None, hi=None, choices=None):
        self.name, self.type, self.scale, self.lo, self.hi, self.choices = name, type_, scale, lo, hi, choices

    @property
    def numeric(self):
        return self.type != "categorical"

    @property
    def log(self):
        return self.scale == "log"

    def kind_text(self):
        return self.type + (", log scale" if self.log else "")

    def domain_text(self):
        if not self.numeric:
            return ", ".join(self.choices)
        return "–" if self.lo is None else f"[{fmt(self.lo, 6)}, {fmt(self.hi, 6)}]"


class Space:
    """A program's parameters in the space's order, and where they were read (every refusal about
    them names it): config.toml, the space file's text a refine or compare recorded, or, when no
    space was recorded, the columns of the run's CSV."""

    def __init__(self, parameters, source, note=""):
        self.parameters, self.source, self.note = parameters, source, note

    def names(self):
        return [p.name for p in self.parameters]

    def names_text(self):
        return ", ".join(self.names())


def shown(value, width=60):
    """A value from a file, as JSON text cut to width (TOML dates as their text)."""
    return json.dumps(value, default=str, ensure_ascii=False)[:width]


def is_number(value):
    return isinstance(value, (int, float)) and not isinstance(value, bool)


def read_space(entries, source):
    """[[parameters]] entries (config.toml's, or those of a recorded space file) as a Space, each
    entry checked: name, type (real, integer, categorical), scale (linear, log; a log scale needs
    a range above 0, a categorical has none) and range, or a categorical's choices."""
    if not isinstance(entries, list) or not entries:
        fail(source, "no [[parameters]] entry: a program's space declares at least one parameter")
    parameters, seen = [], set()
    for k, e in enumerate(entries):
        at = f"parameters[{k}]"
        if not isinstance(e, dict):
            fail(source, f"{at} is {shown(e)}, not a table")
        name = e.get("name")
        if not isinstance(name, str) or not name:
            fail(source, f"{at}.name is {shown(name)}: give the parameter's name")
        at += f" ({name})"
        if name in seen:
            fail(source, f"{at}: declared twice; names must be unique")
        seen.add(name)
        type_ = e.get("type", "real")
        if type_ not in PARAMETER_TYPES:
            fail(source, f"{at}.type = {shown(type_)}: one of {', '.join(PARAMETER_TYPES)}")
        scale = e.get("scale", "linear")
        if scale not in SCALES:
            fail(source, f"{at}.scale = {shown(scale)}: one of {', '.join(SCALES)}")
        if type_ == "categorical":
            if scale == "log":
                fail(source, f'{at}.scale = "log": a categorical parameter is drawn at its choices\' positions, '
                             "not on a log axis (allowed: linear)")
            choices = e.get("choices")
            if not isinstance(choices, list) or not choices or not all(isinstance(c, str) for c in choices):
                fail(source, f"{at}.choices is {shown(choices)}: a categorical needs a list of its choices (text)")
            parameters.append(Parameter(name, type_, choices=list(choices)))
            continue
        bounds = e.get("range")
        if not isinstance(bounds, list) or len(bounds) != 2 or not all(is_number(v) for v in bounds) \
                or bounds[0] > bounds[1]:
            fail(source, f"{at}.range is {shown(bounds)}, not [LOW, HIGH] (two numbers, LOW ≤ HIGH)")
        if scale == "log" and bounds[0] <= 0:
            fail(source, f'{at}.range = {shown(bounds)} with scale = "log": a log axis needs a range above 0')
        parameters.append(Parameter(name, type_, scale, float(bounds[0]), float(bounds[1])))
    return Space(parameters, source)


def recorded_space(settings, source):
    """The Space in a run's recorded objective settings ({"objective": {"space": TEXT}}, the
    --space file's text as refine and compare record it), or None when there is none."""
    objective = settings.get("objective") if isinstance(settings, dict) else None
    text = objective.get("space") if isinstance(objective, dict) else None
    if not isinstance(text, str) or not text.strip():
        return None
    where = f"{source} (objective.space, the --space file's text)"
    try:
        tables = tomllib.loads(text)
    except tomllib.TOMLDecodeError as e:
        fail(where, f"not valid TOML ({e})")
    return read_space(tables.get("parameters"), where)


def inferred_space(names, rows, source, prefix=""):
    """A Space for a run that recorded none: the named columns of its CSV, each a real on a linear
    scale, or, where a value is not a number, a categorical whose choices are its values in the
    order they first appear."""
    parameters = []
    for name in names:
        values = [r[prefix + name] for r in rows]
        try:
            numbers = [float(v) for v in values]
            parameters.append(Parameter(name, "real", lo=min(numbers, default=None), hi=max(numbers, default=None)))
        except ValueError:
            parameters.append(Parameter(name, "categorical", choices=list(dict.fromkeys(values))))
    return Space(parameters, source, f"No space was recorded with the run: the parameters are {source}'s columns, "
                                     "each drawn on a linear axis (or at its values' positions).")


def check_value(p, value, path, where=""):
    """A parameter's value as a file of the run holds it: a number, or one of a categorical's
    choices (its text)."""
    if p.numeric:
        if not is_number(value):
            fail(path, f"'{p.name}'{where} is {shown(value, 40)}, not a number")
    elif value not in p.choices:
        fail(path, f"'{p.name}'{where} is {shown(value, 40)}, not one of its choices ({', '.join(p.choices)})")
    return value


def point_of(obj, space, path, where=""):
    """The space's parameters of a JSON object (best.json, a hall-of-fame entry, a start point)."""
    if not isinstance(obj, dict):
        fail(path, f"{where.strip() or 'the point'} is not an object")
    point = {}
    for p in space.parameters:
        if p.name not in obj:
            fail(path, f"no '{p.name}'{where} (a parameter of the space in {space.source})")
        point[p.name] = check_value(p, obj[p.name], path, where)
    return point


def csv_points(rows, space, path, prefix=""):
    """The space's parameters of a CSV's rows (column prefix + name) as lists by name: numbers, or
    a categorical's choices."""
    values = {}
    for p in space.parameters:
        column = prefix + p.name
        if p.numeric:
            values[p.name] = [number(r, column, path, k + 2) for k, r in enumerate(rows)]
        else:
            values[p.name] = [check_value(p, r[column], path, f" on line {k + 2}") for k, r in enumerate(rows)]
    return values


def choose_axes(space, axes):
    """The parameters a chart of points is drawn over: --axes NAME,NAME (or one NAME: a 1-D chart,
    fitness against it), else the space's first two numeric parameters (its categorical ones after
    them where it has fewer); a space of one parameter gives a 1-D chart."""
    names = space.names()
    if axes is None:
        ordered = [p for p in space.parameters if p.numeric] + [p for p in space.parameters if not p.numeric]
        return ordered[:2]
    wanted = axes.split(",")
    if len(wanted) > 2 or "" in wanted:
        fail(space.source, f"--axes {axes!r}: give NAME,NAME (or one NAME for a 1-D chart) of the space's "
                           f"parameters ({space.names_text()})")
    for name in wanted:
        if name not in names:
            fail(space.source, f"--axes {axes}: no parameter '{name}' in the space (names: {space.names_text()})")
    if len(wanted) == 2 and wanted[0] == wanted[1]:
        fail(space.source, f"--axes {axes}: the same parameter twice; give two of {space.names_text()}")
    return [space.parameters[names.index(n)] for n in wanted]


def positions(p, values):
    """Where values sit on p's axis: numbers as they are (a log axis spaces them itself), a
    categorical's choices at their places 0, 1, 2, ... in the order the space gives them."""
    return list(values) if p.numeric else [p.choices.index(v) for v in values]


def density_positions(p, values):
    """Where values sit on p's axis in a density: log10 of a log-scaled parameter's (plotly lays a
    heat map's cells out linearly, so a density is drawn over log10 values on a linear axis)."""
    return [log10(v) for v in values] if p.numeric and p.log else positions(p, values)


def density_span(p):
    """A categorical's density cells centred on its choices; None: the values' own span."""
    return None if p.numeric else ((-0.5, len(p.choices) - 0.5), len(p.choices))


def space_axis(update, p, in_density=False):
    """An axis of a program's chart: titled by the parameter's name; log-scaled ones on a log axis
    (in a density, log10 of the value on a linear one); a categorical's choices at their positions."""
    if not p.numeric:
        update(title_text=plotly_text(p.name), tickmode="array", tickvals=list(range(len(p.choices))),
               ticktext=[plotly_text(c) for c in p.choices], range=[-0.5, len(p.choices) - 0.5])
    elif p.log and in_density:
        update(title_text=plotly_text(f"log10 {p.name}"))
    elif p.log:
        update(title_text=plotly_text(f"{p.name}  (log axis)"), type="log")
    else:
        update(title_text=plotly_text(p.name))


def value_text(p, value, digits=4):
    """A parameter's value as the page shows it: an integer whole, a real rounded, a choice as its text."""
    if not p.numeric:
        return str(value)
    if p.type == "integer" and float(value).is_integer():
        return str(int(value))
    return fmt(float(value), digits)


def point_hover(space, point, extra=()):
    """A point's hover text: each parameter's name and value, then (label, text) pairs, as plotly
    text (the names and choices are the user's)."""
    lines = [f"{p.name} = {value_text(p, point[p.name])}" for p in space.parameters] + [f"{k} {v}" for k, v in extra]
    return "<br>".join(plotly_text(line) for line in lines)


def point_label(space, point):
    """A point's parameters as one line: x = 1.2, kind = b."""
    return ", ".join(f"{p.name} = {value_text(p, point[p.name], 3)}" for p in space.parameters)


def parameters_html(space, point, id_="answer-parameters"):
    """The answer's parameters as a table: name, value (the exact one in data-value, id
    answer-parameter-NAME), type, range or choices."""
    rows = []
    for p in space.parameters:
        v = point[p.name]
        exact = repr(float(v)) if p.numeric else str(v)
        rows.append(f'<tr data-parameter="{esc(p.name)}"><th>{esc(p.name)}</th>'
                    f'<td class="num"><span id="answer-parameter-{esc(p.name)}" data-value="{esc(exact)}">'
                    f"{esc(value_text(p, v, 6))}</span></td><td>{esc(p.kind_text())}</td>"
                    f"<td>{esc(p.domain_text())}</td></tr>")
    return (f'<div class="scroll"><table id="{esc(id_)}"><thead><tr><th>parameter</th><th>value</th><th>type</th>'
            f'<th>range or choices</th></tr></thead><tbody>{"".join(rows)}</tbody></table></div>')


def program_answer_html(space, point, fitness, ci=None, note="", label="fitness"):
    """A program's headline: its parameters' values as a table, then the fitness (with its 95% CI)."""
    ci_part = ""
    if ci is not None:
        ci_part = (f', <span id="answer-ci" data-value="{esc(json.dumps(clean(ci)))}">'
                   f"95% CI [{ci[0]:.4f}, {ci[1]:.4f}]</span>")
    return (f'<div class="answer">{parameters_html(space, point)}'
            f'<div><b>{esc(label)}</b> = {value_span("answer-fitness", fitness, f"{fitness:.4f}")}{ci_part}</div>'
            "</div>" + (f"<p>{esc(note)}</p>" if note else "") +
            (f'<p class="caption">{esc(space.note)}</p>' if space.note else ""))


def answer_marker(fig, axes, point, fitness=None, label="answer", symbol="x"):
    """The answer (or a start point) marked on a chart over the axes (1-D: at its fitness)."""
    if point is None or (len(axes) == 1 and fitness is None):
        return
    x = positions(axes[0], [point[axes[0].name]])
    y = [fitness] if len(axes) == 1 else positions(axes[1], [point[axes[1].name]])
    style = (dict(symbol="x", size=13, color="white", line=dict(color="black", width=2)) if symbol == "x" else
             dict(symbol="circle-open", size=14, color="black", line=dict(width=2)))
    where = ", ".join(f"{p.name} = {value_text(p, point[p.name], 3)}" for p in axes)
    fig.add_trace(go.Scatter(x=x, y=y, mode="markers", marker=style, name=plotly_text(f"{label} ({where})")))


def axes_layout(fig, axes, in_density=False, y_title="fitness (training)"):
    space_axis(fig.update_xaxes, axes[0], in_density)
    if len(axes) == 2:
        space_axis(fig.update_yaxes, axes[1], in_density)
    else:
        fig.update_yaxes(title_text=y_title)


def axes_title(axes):
    return f"over ({axes[0].name}, {axes[1].name})" if len(axes) == 2 else f"along {axes[0].name}"


def chart_space_population(train, space, axes, best):
    """Every training evaluation over the two axes (or fitness against one), coloured by its
    generation; a density beyond DENSITY_GENERATIONS generations."""
    gen = [e["generation"] for e in train]
    fitness = [e["fitness"] for e in train]
    values = {p.name: [e[p.name] for e in train] for p in space.parameters}
    generations = len(set(gen))
    one = len(axes) == 1
    fig = go.Figure()
    data = {"axes": [p.name for p in axes], "parameters": space.names(), "evaluations": len(train),
            "generations": generations}
    bar = dict(y=0.5, len=1.0, yanchor="middle", x=1.02)
    in_density = generations > DENSITY_GENERATIONS
    if in_density:
        xs = density_positions(axes[0], values[axes[0].name])
        ys = fitness if one else density_positions(axes[1], values[axes[1].name])
        spans = [density_span(axes[0]), None if one else density_span(axes[1])]
        d = density(xs, ys, spans=spans)
        names = [f"log10 {p.name}" if p.numeric and p.log else p.name for p in axes] + (["fitness"] if one else [])
        fig.add_trace(density_trace(d, "Viridis", bar, plotly_text(names[0]), plotly_text(names[1])))
        data.update(mode="density", **d)
        caption = (f"{generations} generations, so every one of the {len(train)} training evaluations is counted "
                   f"in a density (log colour scale) instead of drawn as a point.")
    else:
        keep = subsample(len(train))
        x = positions(axes[0], [values[axes[0].name][k] for k in keep])
        y = [fitness[k] for k in keep] if one else positions(axes[1], [values[axes[1].name][k] for k in keep])
        hover = [point_hover(space, {n: values[n][k] for n in values},
                             (("generation", gen[k]), ("fitness", fmt(fitness[k])))) for k in keep]
        fig.add_trace(go.Scatter(
            x=x, y=y, mode="markers", text=hover, hovertemplate="%{text}<extra></extra>",
            marker=dict(color=[gen[k] for k in keep], colorscale="Viridis", opacity=0.8,
                        size=9 if len(keep) <= 500 else 6 if len(keep) <= 5000 else 4,
                        colorbar=dict(title=dict(text="generation", side="right"), **bar,
                                      **(dict(dtick=1, tick0=0) if generations <= 12 else {}))),
            name="parameters evaluated (colour: generation)"))
        data.update(mode="points", drawn=len(keep), generation=[gen[k] for k in keep],
                    fitness=[fitness[k] for k in keep], values={n: [v[k] for k in keep] for n, v in values.items()})
        caption = f"Every point evaluated in training ({len(train)}), coloured by its generation."
        if len(keep) < len(train):
            caption += (f" Drawn: {len(keep)} of the {len(train)} evaluations, evenly spaced through the run "
                        f"(at most {MAX_POINTS}).")
    if best is not None and not (in_density and any(p.numeric and p.log for p in axes)):
        answer_marker(fig, axes, best["point"], best["fitness"], "answer (held-out fitness)" if one else "answer")
    if one:
        caption += f" Fitness against {axes[0].name}: the space has one parameter." if len(space.parameters) == 1 \
            else f" Fitness against {axes[0].name} (--axes names one parameter)."
    elif len(space.parameters) > 2:
        rest = [n for n in space.names() if n not in data["axes"]]
        caption += (f" The other parameters ({', '.join(rest)}) are in the next chart"
                    + ("." if in_density else " and each point's hover text."))
    base_layout(fig, None, None, 620)
    axes_layout(fig, axes, in_density)
    return Chart("population", f"The population {axes_title(axes)}", fig, data, caption, 620)


def chart_space_genes(train, space):
    """Each parameter against the generation, one row each: points, or a density for a long run."""
    gen = [e["generation"] for e in train]
    generations = len(set(gen))
    rows = len(space.parameters)
    fig = make_subplots(rows=rows, cols=1, shared_xaxes=True, vertical_spacing=min(0.06, 0.3 / max(rows - 1, 1)))
    data = {"evaluations": len(train), "parameters": space.names()}
    in_density = generations > DENSITY_GENERATIONS
    if in_density:
        data.update(mode="density", densities={})
        for row, p in enumerate(space.parameters, start=1):
            d = density(gen, density_positions(p, [e[p.name] for e in train]), bins_x=min(generations, 250),
                        bins_y=50, spans=[None, density_span(p)])
            fig.add_trace(density_trace(d, "Blues", {}, "generation", plotly_text(p.name), showscale=row == 1),
                          row=row, col=1)
            data["densities"][p.name] = d
        caption = (f"Each parameter's distribution per generation (a density on a log colour scale: {generations} "
                   "generations).")
    else:
        keep = subsample(len(train))
        data.update(mode="points", drawn=len(keep), generation=[gen[k] for k in keep], values={})
        for row, p in enumerate(space.parameters, start=1):
            values = [train[k][p.name] for k in keep]
            fig.add_trace(go.Scatter(x=[gen[k] for k in keep], y=positions(p, values), mode="markers",
                                     marker=dict(size=5, color=COLOURS[0], opacity=0.5), showlegend=False,
                                     name=plotly_text(p.name)), row=row, col=1)
            data["values"][p.name] = values
        caption = "Each point's parameters against its generation."
        if len(keep) < len(train):
            caption += f" Drawn: {len(keep)} of {len(train)} evaluations, evenly spaced."
    height = max(360, 110 + 170 * rows)
    base_layout(fig, None, None, height, showlegend=False)
    fig.update_xaxes(title_text="generation", row=rows, col=1)
    whole_ticks(fig.update_xaxes, generations)
    for row, p in enumerate(space.parameters, start=1):
        space_axis(lambda **kw: fig.update_yaxes(row=row, col=1, **kw), p, in_density)
    return Chart("genes", "Each parameter over the generations", fig, data, caption, height)


def chart_space_held_out(held, best, space):
    """Each finalist's training fitness beside its held-out fitness (CI where best.json has it)."""
    held = sorted(held, key=lambda e: -e["fitness"] if math.isfinite(e["fitness"]) else math.inf)

    def key(e):
        return tuple(json.dumps(e.get(n)) for n in space.names())

    cis = {key(e): e["ci"] for e in (best or {}).get("hall_of_fame", []) if isinstance(e, dict) and "ci" in e}
    short = len(space.parameters) <= 4  # the parameters fit under the bar; else they are in the hover
    labels = ["<br>".join([f"#{k + 1}"] + ([plotly_text(f"{p.name} {value_text(p, e[p.name], 3)}")
                                            for p in space.parameters] if short else []))
              for k, e in enumerate(held)]
    hover = [point_hover(space, e) for e in held]
    training = [e.get("training_fitness") for e in held]
    training = [float(t) if is_number(t) else math.nan for t in training]
    held_fit = [e["fitness"] for e in held]
    ci = [cis.get(key(e)) for e in held]
    fig = go.Figure()
    fig.add_trace(go.Bar(x=labels, y=training, name="training fitness (the GA's runs)", marker_color="#9ecae1",
                         text=hover, hovertemplate="%{text}<br>training fitness %{y:.4g}<extra></extra>",
                         textposition="none"))
    fig.add_trace(go.Bar(
        x=labels, y=held_fit, name="held-out fitness (95% CI where best.json's hall of fame has it)",
        marker_color=COLOURS[0], text=hover, hovertemplate="%{text}<br>held-out fitness %{y:.4g}<extra></extra>",
        textposition="none",
        error_y=ci_error_bars(ci, held_fit)))
    height = 480 + (30 * len(space.parameters) if short else 0)
    # The legend above the chart: below it, it would cover the finalists' labels.
    base_layout(fig, "finalist (ranked by held-out fitness)", PROGRAM_FITNESS_LABEL, height, barmode="group")
    fig.update_layout(legend=dict(yanchor="bottom", y=1.02), margin=dict(t=60))
    data = {"parameters": space.names(), "values": {n: [e[n] for e in held] for n in space.names()},
            "training_fitness": training, "held_out_fitness": held_fit, "ci": ci,
            "simulations": [e.get("simulations") for e in held]}
    caption = held_out_caption(training, held_fit, f"The {len(held)} distinct best of the last generation, "
                                                   "re-evaluated on held-out runs of the program.")
    return Chart("held-out", "The held-out stage", fig, data, caption, height)


def chart_space_refine_points(ev, space, axes, best, start):
    """Where a refine's evaluations went over the axes (or their fitness along one), in order."""
    fig = go.Figure()
    keep = subsample(len(ev["index"]))
    one = len(axes) == 1
    x = positions(axes[0], [ev["values"][axes[0].name][k] for k in keep])
    y = [ev["fitness"][k] for k in keep] if one else positions(axes[1], [ev["values"][axes[1].name][k] for k in keep])
    hover = [point_hover(space, {n: v[k] for n, v in ev["values"].items()},
                         (("evaluation", ev["index"][k]), ("fitness", fmt(ev["fitness"][k])))) for k in keep]
    fig.add_trace(go.Scatter(
        x=x, y=y, mode="markers+lines", line=dict(width=0.5, color="rgba(0,0,0,0.25)"), text=hover,
        hovertemplate="%{text}<extra></extra>",
        marker=dict(size=7, color=[ev["index"][k] for k in keep], colorscale="Viridis",
                    colorbar=dict(title=dict(text="evaluation", side="right"), x=1.02, y=0.5, len=1.0)),
        name="evaluations, in order"))
    if not one:
        answer_marker(fig, axes, start, label="start", symbol="circle")
    answer_marker(fig, axes, best["point"], best["training_fitness"], "answer")
    base_layout(fig, None, None, 600)
    axes_layout(fig, axes)
    data = {"axes": [p.name for p in axes], "parameters": space.names(), "index": [ev["index"][k] for k in keep],
            "fitness": [ev["fitness"][k] for k in keep],
            "values": {n: [v[k] for k in keep] for n, v in ev["values"].items()}, "drawn": len(keep),
            "evaluations": len(ev["index"])}
    caption = "Where the evaluations went, coloured by their order."
    if one:
        caption += f" Fitness against {axes[0].name}" + (": the space has one parameter." if len(space.parameters) == 1
                                                         else " (--axes names one parameter).")
    if len(keep) < len(ev["index"]):
        caption += f" Drawn: {len(keep)} of {len(ev['index'])}, evenly spaced."
    return Chart("refine-points", f"The evaluations {axes_title(axes)}", fig, data, caption, 600)


def chart_space_compare_answers(runs, summary, space, axes):
    """Each run's best-so-far at the last checkpoint over the axes (or its held-out fitness along one)."""
    final = max(runs["checkpoint"]) if runs["checkpoint"] else 0
    one = len(axes) == 1
    fig = go.Figure()
    data = {"checkpoint": final, "axes": [p.name for p in axes], "parameters": space.names(), "optimisers": {}}
    for k, name in enumerate(dict.fromkeys(runs["optimiser"])):
        idx = [i for i, o in enumerate(runs["optimiser"]) if o == name and runs["checkpoint"][i] == final]
        held = [runs["held_out_fitness"][i] for i in idx]
        x = positions(axes[0], [runs["values"][axes[0].name][i] for i in idx])
        y = held if one else positions(axes[1], [runs["values"][axes[1].name][i] for i in idx])
        hover = [point_hover(space, {n: v[i] for n, v in runs["values"].items()},
                             (("held-out fitness", fmt(runs["held_out_fitness"][i])),)) for i in idx]
        fig.add_trace(go.Scatter(x=x, y=y, mode="markers", name=plotly_text(name), text=hover,
                                 hovertemplate="%{text}<extra></extra>",
                                 marker=dict(size=10, color=COLOURS[k % len(COLOURS)], opacity=0.8,
                                             line=dict(color="black", width=0.5))))
        data["optimisers"][name] = {"values": {n: [v[i] for i in idx] for n, v in runs["values"].items()},
                                    "held_out_fitness": held}
    base_layout(fig, None, None, 580)
    axes_layout(fig, axes, y_title="held-out fitness")
    return Chart("compare-answers", "Where the runs ended", fig, data,
                 f"Each run's best-so-far at the last checkpoint ({summary.get('budget', final)} runs of the program), "
                 f"{axes_title(axes)}.", 580)


def program_config_text(text):
    """config.toml's text without the GA's keys for the paper's controller gene (PAPER_GA_KEYS,
    PAPER_GA_TABLES), which a program's run writes but its space does not use."""
    out, table = [], None
    for line in text.splitlines(keepends=True):
        bare = line.strip()
        if bare.startswith("["):
            table = bare.strip("[]").strip()
        if table in PAPER_GA_TABLES or (table == "ga" and bare.split("=", 1)[0].strip() in PAPER_GA_KEYS):
            continue
        if not bare and out and not out[-1].strip():
            continue  # one blank line where a table was left out
        out.append(line)
    return "".join(out)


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


def evolve_settings(folder, run, ga, rows, train, held, evaluations_path, problem):
    """An evolve page's settings table: the run's seed, generations, population and engine, then
    `problem`'s rows (the paper's protocol and trials, or the program's parameters and runs), then
    what was read and whether the run can be resumed."""
    checkpoint = os.path.exists(os.path.join(folder, "checkpoint.json"))
    return ([("seed", run.get("seed")), ("generations", f"{len(rows)} written of {ga.get('generations', '?')}"),
             ("population", ga.get("population")), ("engine", run.get("engine"))] + problem +
            [("evaluations read", f"{len(train)} training, {len(held)} held-out, from "
                                  f"{os.path.basename(evaluations_path)}"),
             ("checkpoint", "checkpoint.json: --resume continues the run" if checkpoint else "none")])


def read_best_json(path):
    """An evolve run's best.json, with the fields the page shows checked."""
    best = read_json(path)
    paper_point(best, path)
    field(best, "trials", path)
    ci = field(best, "ci", path, list)
    if len(ci) != 2 or not all(is_number(v) and math.isfinite(v) for v in ci):
        fail(path, f"'ci' is {json.dumps(ci)[:40]}, not [low, high], two finite numbers")
    hall = best.setdefault("hall_of_fame", [])
    if not isinstance(hall, list):
        fail(path, "'hall_of_fame' is not a list")
    for k, e in enumerate(hall):
        paper_point(e, path, where=f" in hall_of_fame[{k}]")
    return best


def paper_point(obj, path, where=""):
    """The paper's answer as evolve and refine write it: θ in [0, 1], ρ in (0, 1e300], a finite
    fitness (the paper's is a proportion; fit-sim's runs score −loss)."""
    bounded(obj, "theta", path, 0.0, 1.0, where)
    bounded(obj, "rho", path, 0.0, 1e300, where, low_open=True)
    bounded(obj, "fitness", path, where=where)


def hall_of_fame_html(hall):
    """The re-evaluated best, with the simulator's counts (n, s, d, c)."""
    measures = ["n", "s", "d", "c", "trials", "training_fitness"]
    extra = [k for k in hall[0] if k not in ["theta", "rho", "rho_gene", "fitness", "ci", "n", "s", "d", "c"]
             + measures]
    header = (["rank", "θ", "ρ", "log10 ρ", "held-out fitness", "95% CI", "n", "s (s)", "d (s)", "c", "trials",
               "training fitness"] + extra)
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
    run = config.get("run") if isinstance(config.get("run"), dict) else {}
    if run.get("engine") == "program":  # evolve --objective-command: the problem is the program's space
        return evolve_program_page(folder, options, gens, rows, config_text, config)
    paper_only(folder, options)
    evaluations_path, train, held, note = read_evaluations(folder)
    if not train:
        fail(evaluations_path, "no training evaluations")
    best_path = os.path.join(folder, "best.json")
    best = read_best_json(best_path) if os.path.exists(best_path) else None  # none while running

    def table(name):
        return config.get(name) if isinstance(config.get(name), dict) else {}

    ga, run = table("ga"), table("run")
    blocks = ["<h2>The answer</h2>"]
    if best is not None:
        blocks.append(answer_html(best["theta"], best["rho"], best["fitness"], best["ci"],
                                  f"Held-out fitness over {best['trials']} trials; training fitness "
                                  f"{fmt(best.get('training_fitness'))}."))
        shown = {"theta", "rho", "fitness", "ci", "trials", "training_fitness", "hall_of_fame"}
        blocks.append(settings_html([(k, v) for k, v in best.items() if k not in shown], "best.json"))
        if best["hall_of_fame"]:
            blocks.append(hall_of_fame_html(best["hall_of_fame"]))
    else:
        blocks.append('<p id="no-answer">No best.json: the run has not finished (generation '
                      f"{gens['generation'][-1]} of {ga.get('generations', '?')} written).</p>")
    blocks += [chart_fitness(gens, best), chart_population(train, best, options.landscape), chart_genes(train)]
    blocks.append(chart_held_out(held, best) if held else
                  "<h2>The held-out stage</h2><p>No held-out lines in the evaluations yet.</p>")
    if best is not None:
        blocks += ["<h2>The answer's replay</h2>", replay_html(folder, options, best["theta"], best["rho"])]
    variants = config.get("variants") if isinstance(config.get("variants"), list) else []
    trials = ", ".join(f"{v.get('name', '?')}: {v.get('trials', '?')}" for v in variants if isinstance(v, dict))
    settings = evolve_settings(folder, run, ga, rows, train, held, evaluations_path, [
        ("protocol", config.get("name")), ("training trials per variant", trials or None),
        ("held-out trials per variant", ga.get("held_out_trials")), ("training simulations", gens["simulations"][-1])])
    blocks += ["<h2>Settings</h2>", settings_html([(k, v) for k, v in settings if v is not None])]
    if note:
        blocks.append(f'<p class="warn">{esc(note)}.</p>')
    blocks += ["<h3>config.toml</h3>", pre(config_text, "config-toml")]
    return Page("evolve", f"GA run {os.path.basename(os.path.abspath(folder))}",
                f"seed {run.get('seed', '?')}, {len(rows)} generations of {ga.get('population', '?')}", blocks)


def refine_page(folder, options):
    best_path = os.path.join(folder, "best.json")
    best = read_json(best_path)
    algorithm = field(best, "algorithm", best_path, str)
    if best.get("engine") in ("program", "python"):  # a program's space (--objective-command, or
        bounded(best, "fitness", best_path)              # a Python callable: swarmtune.optimize, AskTell)
        return refine_program_page(folder, options, best, best_path, algorithm)
    paper_only(folder, options)
    paper_point(best, best_path)
    ev_path = os.path.join(folder, "evaluations.csv")
    numeric = ["index", "theta", "log10_rho", "fitness", "valid", "cumulative"]
    _, rows = read_csv(ev_path, numeric + ["phase"])
    if not rows:
        fail(ev_path, "no evaluations")
    ev = columns(rows, numeric, ev_path, integer=("index", "valid", "cumulative"))
    ev["phase"] = [r["phase"] for r in rows]
    held = best.get("held_out") if isinstance(best.get("held_out"), dict) else None
    blocks = ["<h2>The answer</h2>"]
    if held is not None:
        ci = field(held, "ci", best_path, list, " in held_out")
        blocks.append(answer_html(best["theta"], best["rho"], best["fitness"], ci,
                                  f"Held-out fitness over {held.get('trials', '?')} trials; training fitness "
                                  f"{fmt(best.get('training_fitness'))}."))
        variants = [v for v in held.get("variants", []) if isinstance(v, dict)]
        if variants:
            blocks.append(table_html(["variant", "held-out fitness", "95% CI", "n", "s (s)", "d (s)", "c", "trials"],
                                     [[v.get("name"), v.get("fitness"), ci_text(v.get("ci"))]
                                      + [v.get(k) for k in ("n", "s", "d", "c", "trials")] for v in variants]))
    else:
        blocks.append(answer_html(best["theta"], best["rho"], best["fitness"], None,
                                  "Training fitness (no held-out re-evaluation: --held-out-trials 0)."))
    blocks += [chart_refine_curve(ev), chart_refine_points(ev, best, options.landscape)]
    blocks += ["<h2>The answer's replay</h2>", replay_html(folder, options, best["theta"], best["rho"])]
    blocks += ["<h2>Settings</h2>", settings_html([(k, v) for k, v in best.items() if k != "held_out"], "best.json")]
    protocol = os.path.join(folder, "protocol.toml")
    if os.path.exists(protocol):
        blocks += ["<h3>protocol.toml</h3>", pre(read_toml(protocol)[0], "protocol-toml")]
    return Page("refine", f"refine run {os.path.basename(os.path.abspath(folder))}",
                f"{algorithm}, budget {best.get('budget', '?')} simulations, seed {best.get('seed', '?')}", blocks)

def read_program_best(path, space):
    """A program's evolve best.json: its parameters by name, fitness, CI and hall of fame, checked."""
    best = read_json(path)
    bounded(best, "fitness", path)
    ci = field(best, "ci", path, list)
    if len(ci) != 2 or not all(is_number(v) and math.isfinite(v) for v in ci):
        fail(path, f"'ci' is {json.dumps(ci)[:40]}, not [low, high], two finite numbers")
    best["point"] = point_of(best, space, path)
    hall = best.setdefault("hall_of_fame", [])
    if not isinstance(hall, list):
        fail(path, "'hall_of_fame' is not a list")
    for k, e in enumerate(hall):
        where = f" in hall_of_fame[{k}]"
        point_of(e, space, path, where)
        bounded(e, "fitness", path, where=where)
    return best


def program_hall_of_fame_html(hall, space):
    """The re-evaluated best: each one's parameters by name, its held-out fitness and runs."""
    names = space.names()
    measures = ["trials", "training_fitness"]
    extra = [k for k in hall[0] if k not in names + ["fitness", "ci"] + measures]
    header = ["rank"] + names + ["held-out fitness", "95% CI", "runs", "training fitness"] + extra
    rows = [[k + 1] + [value_text(p, e[p.name], 12) for p in space.parameters]
            + [e["fitness"], ci_text(e.get("ci"))] + [e.get(key) for key in measures + extra]
            for k, e in enumerate(hall)]
    return "<h3>Hall of fame</h3>" + table_html(header, rows, id_="hall-of-fame")


def program_intro(objective, runs=None):
    trials = "" if runs is None else f", {esc(str(runs))} run(s) per evaluation in training"
    return (f"<p>The objective was a program: <code>{esc(str(objective.get('command', '?')))}</code> "
            f"(--objective-command){trials}. Its parameters are its space's own.</p>")


def paper_only(folder, options):
    """--axes names a program's parameters: the paper's charts are drawn over θ and log10 ρ."""
    if options.axes is not None:
        fail(folder, f"--axes {options.axes}: for a program's run (--objective-command), over its space's "
                     "parameters; this run is the paper's controller, drawn over θ and log10 ρ")


def no_landscape(folder, options):
    """--landscape is the simulator's θ × log10 ρ grid: nothing to draw a program's points over."""
    if options.landscape is not None:
        fail(options.landscape["path"], f"--landscape draws the simulator's θ × log10 ρ landscape; {folder} is a "
                                        "program's run (--objective-command), over its own parameters")


def evolve_program_page(folder, options, gens, rows, config_text, config):
    """An evolve run of a program: the space's parameters by name, from config.toml's [[parameters]]."""
    no_landscape(folder, options)
    def table(name):
        return config.get(name) if isinstance(config.get(name), dict) else {}

    ga, run, objective = table("ga"), table("run"), table("objective")
    space = read_space(config.get("parameters"), os.path.join(folder, "config.toml"))
    axes = choose_axes(space, options.axes)
    evaluations_path, train, held, note = read_evaluations(folder, space)
    if not train:
        fail(evaluations_path, "no training evaluations")
    best_path = os.path.join(folder, "best.json")
    best = read_program_best(best_path, space) if os.path.exists(best_path) else None  # none while running
    runs = best.get("held_out_runs", best.get("trials", "?")) if best is not None else None
    blocks = ["<h2>The answer</h2>", program_intro(objective, objective.get("trials", "?"))]
    if best is not None:
        blocks.append(program_answer_html(space, best["point"], best["fitness"], best["ci"],
                                          f"Held-out fitness over {runs} runs of the program; training fitness "
                                          f"{fmt(best.get('training_fitness'))}."))
        shown_keys = set(space.names()) | {"point", "fitness", "ci", "trials", "training_fitness", "hall_of_fame"}
        blocks.append(settings_html([(k, v) for k, v in best.items() if k not in shown_keys], "best.json"))
        if best["hall_of_fame"]:
            blocks.append(program_hall_of_fame_html(best["hall_of_fame"], space))
    else:
        blocks.append('<p id="no-answer">No best.json: the run has not finished (generation '
                      f"{gens['generation'][-1]} of {ga.get('generations', '?')} written).</p>")
    blocks += [chart_fitness(gens, best, True, ga.get("direction") == "minimize"),
               chart_space_population(train, space, axes, best),
               chart_space_genes(train, space)]
    blocks.append(chart_space_held_out(held, best, space) if held else
                  "<h2>The held-out stage</h2><p>No held-out lines in the evaluations yet.</p>")
    settings = evolve_settings(folder, run, ga, rows, train, held, evaluations_path, [
        ("parameters", space.names_text()), ("runs of the program per evaluation", objective.get("trials")),
        ("held-out runs per finalist", ga.get("held_out_trials")),
        ("training runs of the program", gens["simulations"][-1])])
    blocks += ["<h2>Settings</h2>", settings_html([(k, v) for k, v in settings if v is not None])]
    if note:
        blocks.append(f'<p class="warn">{esc(note)}.</p>')
    blocks += ["<h3>config.toml</h3><p class=\"caption\">As the run wrote it, less the GA's keys for the paper's "
               "controller gene (its σ, encoding and bounds), which a program's space does not use.</p>",
               pre(program_config_text(config_text), "config-toml")]
    return Page("evolve", f"GA run {os.path.basename(os.path.abspath(folder))}",
                f"seed {run.get('seed', '?')}, {len(rows)} generations of {ga.get('population', '?')}; "
                f"parameters {space.names_text()}", blocks)


def refine_space(folder, best, best_path, header, rows, ev_path):
    """A refine's space: the --space file's text best.json (or refine.json) recorded, else the
    evaluations.csv columns between round and fitness."""
    space = recorded_space(best, best_path)
    refine_json = os.path.join(folder, "refine.json")
    if space is None and os.path.exists(refine_json):
        space = recorded_space(read_json(refine_json), refine_json)
    if space is None:
        if "round" not in header or "fitness" not in header or header.index("fitness") <= header.index("round") + 1:
            fail(ev_path, "no parameter columns between 'round' and 'fitness', and no space recorded in best.json")
        space = inferred_space(header[header.index("round") + 1:header.index("fitness")], rows, ev_path)
    return space


def python_intro(objective, best):
    """What a Python run's objective was: the callable (optimize) or the values told (AskTell)."""
    direction = best.get("direction", "maximize")
    if objective.get("interface") == "AskTell":
        what = "values told to a <code>swarmtune.AskTell</code>"
    else:
        what = f"a Python callable, <code>{esc(str(objective.get('callable', '?')))}</code> (swarmtune.optimize)"
    return (f"<p>The objective was {what}, to {esc(str(direction))}; one evaluation is one value. "
            "Its parameters are its space's own.</p>")


def refine_program_page(folder, options, best, best_path, algorithm):
    """A refine run of a program: its space from the run's recorded --space text. A Python
    callable's run (engine "python": swarmtune.optimize or AskTell) is drawn the same way, its
    values fn's own in the direction best.json records."""
    python = best.get("engine") == "python"
    minimize = best.get("direction") == "minimize"
    no_landscape(folder, options)
    ev_path = os.path.join(folder, "evaluations.csv")
    header, rows = read_csv(ev_path, ["index", "phase", "fitness", "valid", "cumulative"])
    if not rows:
        fail(ev_path, "no evaluations")
    space = refine_space(folder, best, best_path, header, rows, ev_path)
    axes = choose_axes(space, options.axes)
    _, rows = read_csv(ev_path, ["index", "phase", "fitness", "valid", "cumulative"] + space.names())
    ev = columns(rows, ["index", "fitness", "valid", "cumulative"], ev_path, integer=("index", "valid", "cumulative"))
    ev["phase"] = [r["phase"] for r in rows]
    ev["values"] = csv_points(rows, space, ev_path)
    best["point"] = point_of(best, space, best_path)
    best.setdefault("training_fitness", best["fitness"])
    start = best.get("start")
    start = point_of(start, space, best_path, " in start") if isinstance(start, dict) else None
    held = best.get("held_out") if isinstance(best.get("held_out"), dict) else None
    objective = best.get("objective") if isinstance(best.get("objective"), dict) else {}
    blocks = ["<h2>The answer</h2>", python_intro(objective, best) if python else
              program_intro(objective, objective.get("trials"))]
    if python:
        blocks.append(program_answer_html(space, best["point"], best["fitness"], None,
                                          f"The {'lowest' if minimize else 'highest'} of the "
                                          f"{best.get('evaluations', '?')} values.", "value"))
    elif held is not None:
        ci = field(held, "ci", best_path, list, " in held_out")
        blocks.append(program_answer_html(space, best["point"], best["fitness"], ci,
                                          f"Held-out fitness over {held.get('trials', '?')} runs of the program; "
                                          f"training fitness {fmt(best.get('training_fitness'))}."))
    else:
        blocks.append(program_answer_html(space, best["point"], best["fitness"], None,
                                          "Training fitness (no held-out re-evaluation: --held-out-trials 0)."))
    if start is not None:
        blocks.append(f"<p>Started from {esc(point_label(space, start))}.</p>")
    blocks += [chart_refine_curve(ev, True, space, minimize, "evaluation" if python else None),
               chart_space_refine_points(ev, space, axes, best, start)]
    settings = [(k, v) for k, v in best.items() if k not in set(space.names()) | {"held_out", "point", "objective"}]
    settings += [(f"objective.{k}", v) for k, v in objective.items() if k != "space"]
    blocks += ["<h2>Settings</h2>", settings_html(settings, "best.json")]
    return Page("refine", f"refine run {os.path.basename(os.path.abspath(folder))}",
                f"{algorithm}, budget {best.get('budget', '?')} "
                f"{'evaluations' if python else 'runs of the program'}, seed {best.get('seed', '?')}; "
                f"parameters {space.names_text()}", blocks)


def compare_space(folder, summary, runs_path, run_rows):
    """A comparison's space: the --space text compare-settings.json recorded, else compare.json's
    parameter names with runs.csv's values."""
    settings_path = os.path.join(folder, "compare-settings.json")
    space = recorded_space(read_json(settings_path), settings_path) if os.path.exists(settings_path) else None
    if space is None:
        names = summary.get("parameters")
        if not isinstance(names, list) or not names or not all(isinstance(n, str) for n in names):
            fail(os.path.join(folder, "compare.json"), f"'parameters' is {shown(names)}, not the list of the "
                                                       "space's names (and no compare-settings.json records the space)")
        space = inferred_space(names, run_rows, runs_path)
    return space


def compare_program_answer(space, runs, leader):
    """The leader's best run at the last checkpoint: its parameters and held-out fitness."""
    final = max(runs["checkpoint"])
    idx = [i for i, o in enumerate(runs["optimiser"]) if o == leader and runs["checkpoint"][i] == final
           and math.isfinite(runs["held_out_fitness"][i])]
    if not idx:
        return ""
    top = max(idx, key=lambda i: runs["held_out_fitness"][i])
    point = {n: v[top] for n, v in runs["values"].items()}
    return ("<h3>Its best run</h3>" +
            program_answer_html(space, point, runs["held_out_fitness"][top], None,
                                f"{leader}, repeat {runs['repeat'][top]}: its best-so-far at the last checkpoint "
                                f"({runs['simulations'][top]} runs of the program), the highest held-out fitness "
                                f"of its {len(idx)} runs.", "held-out fitness"))

def csv_table_html(path, needed, id_):
    """A CSV of the run shown as an HTML table, every column as the file has it."""
    header, rows = read_csv(path, needed)
    return table_html(header, [[r[c] for c in header] for r in rows], id_=id_) if rows else "<p>No rows.</p>"


def compare_page(folder, options):
    summary = read_json(os.path.join(folder, "compare.json"))
    program = summary.get("engine") == "program"  # --objective-command: the problem is the program's space
    if program:
        no_landscape(folder, options)
    else:
        paper_only(folder, options)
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
              f'{value_span("answer-fitness", median, f"{median:.4f}")} at {sims} '
              f'{"runs of the program" if program else "simulations"}</div></div>'
              "<p>The paired tests below say whether the optimisers differ beyond the noise.</p>"]
    charts = [chart_compare_curve(curve, summary, program)]
    runs_path = os.path.join(folder, "runs.csv")
    space = None
    if program and os.path.exists(runs_path):
        header, run_rows = read_csv(runs_path, ["optimiser", "repeat", "checkpoint", "simulations",
                                                "held_out_fitness"])
        space = compare_space(folder, summary, runs_path, run_rows)
        axes = choose_axes(space, options.axes)
        missing = [n for n in space.names() if n not in header]
        if missing:
            fail(runs_path, f"no column {', '.join(repr(n) for n in missing)} (a parameter of the space in "
                            f"{space.source}; the header is {','.join(header)})")
        if run_rows:
            runs = columns(run_rows, ["repeat", "checkpoint", "simulations", "held_out_fitness"], runs_path,
                           integer=("repeat", "checkpoint", "simulations"))
            runs["optimiser"] = [r["optimiser"] for r in run_rows]
            runs["values"] = csv_points(run_rows, space, runs_path)
            blocks.append(compare_program_answer(space, runs, leader))
            charts.append(chart_space_compare_answers(runs, summary, space, axes))
    elif program:
        if options.axes is not None:
            fail(runs_path, f"missing: --axes {options.axes} draws the runs it holds")
    elif os.path.exists(runs_path):
        needed = ["optimiser", "checkpoint", "theta", "log10_rho", "held_out_fitness"]
        _, run_rows = read_csv(runs_path, needed)
        if run_rows:
            runs = columns(run_rows, needed[1:], runs_path, integer=("checkpoint",))
            runs["optimiser"] = [r["optimiser"] for r in run_rows]
            charts.append(chart_compare_answers(runs, summary, options.landscape))
    blocks += charts
    table_path = os.path.join(folder, "table.csv")
    if os.path.exists(table_path):
        what = ("the median of each numeric parameter of the runs' answers" if program
                else "the region around (1, 600)")
        blocks += ["<h2>Results table</h2><p>table.csv: each optimiser's final held-out best-so-far (median, "
                   f"quartiles), the share within δ of the landscape's best, and {what}.</p>",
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
    what = "runs of the program" if program else "simulations"
    return Page("compare", f"comparison {os.path.basename(os.path.abspath(folder))}",
                f"{', '.join(final)}; budget {summary.get('budget', '?')} {what}, "
                f"{summary.get('repeats', '?')} repeats, seed {summary.get('seed', '?')}"
                + (f"; parameters {space.names_text()}" if space is not None else ""), blocks)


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
    parser.add_argument("--axes", default=None, metavar="NAME,NAME",
                        help="a program's run (--objective-command): the two parameters its charts of points are "
                             "drawn over (one NAME: fitness against it); default the space's first two numeric ones")
    args = parser.parse_args(argv)
    try:
        kind, source = detect(args.run_dir)
        if args.landscape is not None and kind == "landscape":
            fail(args.landscape, "--landscape is for evolve, refine and compare folders")
        if args.axes is not None and kind == "landscape":
            fail(source, f"--axes {args.axes}: for an evolve, refine or compare folder of a program's run; a "
                         "landscape is drawn over the axes it was made on")
        if args.replay is not None and not os.path.isfile(args.replay):
            fail(args.replay, "no such replay page")
        land = read_landscape(args.landscape) if args.landscape is not None else None
        if land is not None and (land["x_name"], land["y_name"]) != ("theta", "rho"):
            fail(args.landscape, f"a slice along {land['x_name']} × {land['y_name']}, not θ × log10 ρ")
        options = argparse.Namespace(out=args.out or default_out(kind, source), replay=args.replay,
                                     landscape=land, axes=args.axes)
        page = PAGES[kind](source, options)
        write_atomically(options.out, render(page, source))
    except ReportError as e:
        # One line, always; `swarmtune report` asks for its own error form.
        prefix = os.environ.get("SWARMTUNE_REPORT_PREFIX", "report.py")
        print(f"{prefix}: {str(e).replace(chr(10), ' ')}", file=sys.stderr)
        return 2
    print(options.out)
    return 0


if __name__ == "__main__":
    sys.exit(main())
