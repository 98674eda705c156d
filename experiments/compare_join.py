#!/usr/bin/python3
"""Join comparison directories run separately -- `swarmtune compare` for some optimisers,
experiments/optuna/compare.py for others, one directory per optimiser when the runs are long --
into one comparison: every optimiser's rows side by side and the paired tests over ALL pairs,
Holm-corrected together.

Usage: PYTHONPATH=build/experiments/python /usr/bin/python3 experiments/compare_join.py \\
         DIR DIR [DIR ...] --out JOINED
then:  /usr/bin/python3 experiments/plot_compare.py JOINED

The directories must describe the same experiment, or the pairing the tests rely on is gone:
the same master seed (repeat r trains every optimiser on the same trials, from the same start
point), budget, repeats, cost of one evaluation, held-out trials, checkpoints, engine, noise
policy, region and delta, and the same landscape best. A field that differs is an error naming
both files, the field and the two values. An optimiser may appear in one directory only.

A directory's table may be committed compressed (evaluations.csv.gz); it is read as the CSV.

Writes (atomically) runs.csv, evaluations.csv, curve.csv, table.csv (each directory's rows, in
the order of the directories), tests.csv and table.txt (every pair, exact Wilcoxon signed-rank
tests on the paired final held-out values, Holm over all pairs -- the same statistics as
compare's, from the same C++ functions through the module) and compare.json (the shared set-up,
the sources, and the summed simulations and wall time).
"""
import argparse
import csv
import gzip
import json
import math
import os
import sys

try:
    import swarmtune
except ImportError:   # not on PYTHONPATH: the module of this checkout's build/, if built
    sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "build",
                                    "experiments", "python"))
    try:
        import swarmtune
    except ImportError:
        print("compare_join.py: error: the swarmtune module is not importable: build it "
              "(cmake --build build) or set PYTHONPATH to its folder", file=sys.stderr)
        sys.exit(2)

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from compare_files import paired_tests  # noqa: E402  (experiments/compare_files.py)

# Fields of compare.json that define the experiment: they must agree for the runs to pair.
SHARED = ("budget", "repeats", "simulations_per_evaluation", "held_out_trials_per_variant",
          "checkpoints", "seed", "engine", "noise", "region", "delta")
TABLES = ("runs.csv", "evaluations.csv", "curve.csv", "table.csv")


class JoinError(Exception):
    pass


def read_text(folder, name):
    """NAME, or NAME.gz where a large table was committed compressed."""
    path = os.path.join(folder, name)
    try:
        if not os.path.exists(path) and os.path.exists(path + ".gz"):
            with gzip.open(path + ".gz", "rt") as f:
                return f.read()
        with open(path) as f:
            return f.read()
    except OSError as e:
        raise JoinError(f"{path}: cannot read ({e.strerror}); is {folder} a comparison directory?")


def read_summary(folder):
    path = os.path.join(folder, "compare.json")
    try:
        summary = json.loads(read_text(folder, "compare.json"))
    except json.JSONDecodeError as e:
        raise JoinError(f"{path}: not valid JSON (line {e.lineno}: {e.msg})")
    if not isinstance(summary, dict):
        raise JoinError(f"{path}: expected a JSON object")
    for field in SHARED + ("optimisers",):
        if field not in summary:
            raise JoinError(f"{path}: field '{field}' is missing")
    return summary


def landscape_best(summary):
    land = summary.get("landscape")
    return None if land is None else land.get("best_fitness")


def check_same(summaries, folders):
    first, where = summaries[0], os.path.join(folders[0], "compare.json")
    for summary, folder in zip(summaries[1:], folders[1:]):
        path = os.path.join(folder, "compare.json")
        for field in SHARED:
            if summary[field] != first[field]:
                raise JoinError(f"{path}: '{field}' is {json.dumps(summary[field])} but {where} has "
                                f"{json.dumps(first[field])}; only runs of the same experiment pair")
        if landscape_best(summary) != landscape_best(first):
            raise JoinError(f"{path}: the landscape best is {landscape_best(summary)} but {where} has "
                            f"{landscape_best(first)}; 'within delta' would mean two things")
    seen = {}
    for summary, folder in zip(summaries, folders):
        for name in summary["optimisers"]:
            if name in seen:
                raise JoinError(f"{os.path.join(folder, 'compare.json')}: optimiser '{name}' is also in "
                                f"{seen[name]}; an optimiser may come from one directory only")
            seen[name] = folder


def join_tables(folders, name):
    """The header once (it must be the same everywhere) and every directory's rows."""
    out, header = "", None
    for folder in folders:
        text = read_text(folder, name)
        head, _, body = text.partition("\n")
        if header is None:
            header, out = head, head + "\n"
        elif head != header:
            raise JoinError(f"{os.path.join(folder, name)}: its columns differ from "
                            f"{os.path.join(folders[0], name)}'s")
        out += body
    return out


def final_values(folders, names, summary):
    """value[name] = the held-out fitness of each repeat's best-so-far at the last checkpoint."""
    last, repeats = len(summary["checkpoints"]), summary["repeats"]
    value = {n: [None] * repeats for n in names}
    for folder in folders:
        path = os.path.join(folder, "runs.csv")
        with open(path) as f:
            for line, r in enumerate(csv.DictReader(f), start=2):
                if r["optimiser"] not in value or int(r["checkpoint"]) != last:
                    continue
                rep = int(r["repeat"])
                if not 0 <= rep < repeats:
                    raise JoinError(f"{path}:{line}: repeat {rep} is outside 0..{repeats - 1}")
                value[r["optimiser"]][rep] = float(r["held_out_fitness"])
    for n, v in value.items():
        missing = [i for i, x in enumerate(v) if x is None]
        if missing:
            raise JoinError(f"optimiser '{n}' has no final held-out value for repeat(s) {missing}")
    return value


def table_text(table_csv, summary):
    repeats = summary["repeats"]
    text = (f"{'optimiser':<18} {'median':>7} {'IQR':>15} {'within δ':>8} {'region':>8} "
            f"{'reached':>8} {'sims→reg':>10} {'θ̃':>7} {'log ρ̃':>7}\n")
    for r in csv.DictReader(table_csv.splitlines()):
        runs = int(r["runs"])
        share = float(r["share_within_delta"])
        within = "-" if math.isnan(share) else f"{round(share * runs)}/{runs}"
        region = f"{round(float(r['share_in_region_final']) * repeats)}/{repeats}"
        sims = float(r["median_sims_to_region"])
        text += (f"{r['optimiser']:<18} {float(r['median']):>7.4f} "
                 f"[{float(r['q1']):.4f},{float(r['q3']):.4f}] {within:>8} {region:>8} "
                 f"{r['reached_region'] + '/' + str(repeats):>8} "
                 f"{('never' if math.isinf(sims) else f'{sims:.0f}'):>10} "
                 f"{float(r['median_theta']):>7.3f} {float(r['median_log10_rho']):>7.3f}\n")
    return text


def join(folders, out):
    if len(set(os.path.realpath(f) for f in folders)) != len(folders):
        raise JoinError("a directory is named twice")
    summaries = [read_summary(f) for f in folders]
    check_same(summaries, folders)
    names = [n for s in summaries for n in s["optimisers"]]
    files = {name: join_tables(folders, name) for name in TABLES}
    value = final_values(folders, names, summaries[0])
    tests_csv, tests_text = paired_tests(swarmtune, names, [value[n] for n in names])
    joined = {k: v for k, v in summaries[0].items() if k in SHARED or k == "landscape"}
    joined.update({
        "optimisers": names,
        "sources": [{"dir": f, "optimisers": s["optimisers"], "driver": s.get("driver", "swarmtune compare"),
                     "wall_s": s.get("wall_s")} for f, s in zip(folders, summaries)],
        "training_simulations": sum(s.get("training_simulations", 0) for s in summaries),
        "held_out_simulations": sum(s.get("held_out_simulations", 0) for s in summaries),
        "wall_s": sum(s.get("wall_s", 0.0) or 0.0 for s in summaries),
        "table": [t for s in summaries for t in s.get("table", [])],
    })
    files["tests.csv"] = tests_csv
    files["table.txt"] = table_text(files["table.csv"], joined) + "\n" + tests_text
    files["compare.json"] = json.dumps(joined, indent=2, sort_keys=True) + "\n"
    # The result first, then the writes that could fail.
    print(files["table.txt"], end="", flush=True)
    os.makedirs(out, exist_ok=True)
    for name, text in files.items():
        path = os.path.join(out, name)
        with open(path + ".tmp", "w") as f:
            f.write(text)
        os.replace(path + ".tmp", path)
    print(f"{len(names)} optimisers from {len(folders)} directories; {out}/")


def main(argv):
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("dirs", nargs="+", metavar="DIR", help="comparison directories to join")
    parser.add_argument("--out", required=True, help="directory for the joined comparison")
    args = parser.parse_args(argv)
    if len(args.dirs) < 2:
        parser.error("give at least two directories to join")
    try:
        join(args.dirs, args.out)
    except JoinError as e:
        print(f"compare_join.py: error: {e}", file=sys.stderr)
        return 2
    except OSError as e:
        print(f"compare_join.py: error: {e.filename}: {e.strerror}", file=sys.stderr)
        return 2
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
