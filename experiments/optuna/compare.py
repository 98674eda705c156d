#!/usr/bin/python3
"""Optuna's TPE and CMA-ES samplers on a swarmtune protocol, through the Python module, under the
same budget ledger and held-out re-evaluation as `swarmtune compare`, writing the same files.

Usage: PYTHONPATH=build/experiments/python /usr/bin/python3 experiments/optuna/compare.py \\
         [PROTOCOL.toml] --budget SIMS --repeats R --out DIR [--samplers tpe,cmaes] ...
then:  /usr/bin/python3 experiments/plot_compare.py DIR [COMPARE_DIR ...]

Pairing with `swarmtune compare --seed S`: repeat r trains on the same trials (the evaluator's
master seed of repeat r), CMA-ES starts from the same point as the local NLopt algorithms, and
every best-so-far is re-evaluated on the same held-out trials (Stream::held_out, round 0, master
seed S) -- identical trials when the protocol uses common random numbers, as the paper's does.

The ledger: an evaluation costs the protocol's total trials in simulations, and none is started
that would take the run past --budget. --noise crn (default, as compare's) evaluates every point
on round 0 of the training trials; fresh uses round k for the k-th evaluation.

Both samplers search the genotype box (theta, log10 rho) rescaled to the unit square, so that
CMA-ES's one step size sigma0 (Optuna's default, 1/6 of the range) means the same fraction of
each range; TPE is unaffected by the rescaling.
"""
import argparse
import csv
import json
import math
import os
import sys
import time
import warnings

try:
    import optuna
except ImportError:
    print("optuna/compare.py: error: Optuna is not installed for this interpreter "
          f"({sys.executable}); experiments/install-deps.sh installs python3-optuna",
          file=sys.stderr)
    sys.exit(2)
try:
    import swarmtune
except ImportError:   # not on PYTHONPATH: the module of this checkout's build/, if built
    sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "..", "build",
                                    "experiments", "python"))
    try:
        import swarmtune
    except ImportError:
        print("optuna/compare.py: error: the swarmtune module is not importable: build it "
              "(cmake --build build) or set PYTHONPATH to its folder", file=sys.stderr)
        sys.exit(2)

sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), ".."))
from compare_files import paired_tests, row  # noqa: E402  (experiments/compare_files.py)

PAPER_THETA = 1.0
PAPER_LOG_RHO = math.log10(600.0)
SAMPLERS = ("tpe", "cmaes")


def fail(message):
    print(f"optuna/compare.py: error: {message}", file=sys.stderr)
    sys.exit(2)


def make_sampler(name, seed, start):
    if name == "tpe":
        return optuna.samplers.TPESampler(seed=seed)
    # CMA-ES is centred on compare's start point of this repeat (x0), where compare's local
    # algorithms start, and evaluates it first (run_one enqueues it: Optuna would otherwise draw
    # the first point at random, the search space being unknown before one trial completes);
    # ipop restarts use the rest of the budget after it converges.
    return optuna.samplers.CmaEsSampler(x0=start, seed=seed, restart_strategy="ipop",
                                        warn_independent_sampling=False)


def run_one(name, repeat, args, box, cost):
    """One sampler, one repeat: the evaluation log, as ga::LogEntry rows."""
    seeds = swarmtune.repeat_seeds(args.seed, repeat)
    s_theta, s_gene = swarmtune.start_point(args.seed, repeat, box)
    (t_lo, t_hi), (g_lo, g_hi) = box
    start = {"u_theta": (s_theta - t_lo) / (t_hi - t_lo), "u_log10_rho": (s_gene - g_lo) / (g_hi - g_lo)}
    sampler = make_sampler(name, seeds["optimiser"] % 2**32, start)
    study = optuna.create_study(direction="maximize", sampler=sampler)
    if name == "cmaes":
        study.enqueue_trial(start)
    log, cumulative = [], 0
    while cumulative + cost <= args.budget:
        trial = study.ask()
        theta = t_lo + (t_hi - t_lo) * trial.suggest_float("u_theta", 0.0, 1.0)
        gene = g_lo + (g_hi - g_lo) * trial.suggest_float("u_log10_rho", 0.0, 1.0)
        round_ = 0 if args.noise == "crn" else len(log)
        e = swarmtune.evaluate({"theta": theta, "log10_rho": gene}, protocol=args.protocol,
                               trials=args.trials, seed=seeds["training"], threads=args.threads,
                               engine=args.engine, round=round_)
        if e["simulations"] > cost:
            raise RuntimeError(f"an evaluation cost {e['simulations']} simulations, declared {cost}")
        cumulative += e["simulations"]
        valid = bool(e["valid"])
        fitness = e["fitness"] if valid else float("nan")
        log.append({"phase": f"optuna-{name}", "round": round_, "theta": e["theta"],
                    "log10_rho": math.log10(e["rho"]), "rho": e["rho"], "fitness": fitness,
                    "valid": valid, "simulations": e["simulations"], "cumulative": cumulative})
        if valid:
            study.tell(trial, fitness)
        else:
            study.tell(trial, state=optuna.trial.TrialState.FAIL)
    return log


def best_at(log, simulations):
    """ga::best_at: the best valid entry with cumulative <= simulations (first of equals)."""
    best = None
    for i, e in enumerate(log):
        if e["cumulative"] > simulations:
            break
        if e["valid"] and (best is None or e["fitness"] > log[best]["fitness"]):
            best = i
    return best


def landscape_best(path):
    with open(path) as f:
        rows = [r for r in csv.DictReader(f)]
    if not rows:
        fail(f"--landscape {path}: no rows")
    for column in ("theta", "log10_rho", "fitness"):
        if column not in rows[0]:
            fail(f"--landscape {path}: no column {column}")
    best = max(rows, key=lambda r: float(r["fitness"]))
    return {"fitness": float(best["fitness"]), "theta": float(best["theta"]),
            "log10_rho": float(best["log10_rho"])}


def parse_args(argv):
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("protocol", nargs="?", default=None, help="PROTOCOL.toml (default: the paper's)")
    p.add_argument("--samplers", default="tpe,cmaes", help="comma-separated: tpe, cmaes")
    p.add_argument("--budget", type=int, required=True, help="training simulations per run")
    p.add_argument("--repeats", type=int, default=10)
    p.add_argument("--trials", type=int, default=None, help="training trials per variant")
    p.add_argument("--held-out-trials", type=int, default=50, help="per variant (default 50)")
    p.add_argument("--checkpoints", type=int, default=4)
    p.add_argument("--seed", type=int, default=1)
    p.add_argument("--threads", type=int, default=0, help="simulation threads (0 = all)")
    p.add_argument("--engine", default="robot")
    p.add_argument("--noise", default="crn", choices=("crn", "fresh"))
    p.add_argument("--landscape", default=None, help="landscape CSV whose best defines 'within δ'")
    p.add_argument("--delta", type=float, default=0.05)
    p.add_argument("--region-theta", type=float, default=0.15)
    p.add_argument("--region-log10-rho", "--region-log-rho", dest="region_log_rho", type=float, default=0.5)
    p.add_argument("--out", required=True)
    args = p.parse_args(argv)
    args.names = [s for s in args.samplers.split(",") if s]
    for s in args.names:
        if s not in SAMPLERS:
            fail(f"--samplers: unknown sampler '{s}'; valid: {', '.join(SAMPLERS)}")
    if not args.names:
        fail("--samplers: give at least one name")
    if len(set(args.names)) != len(args.names):
        fail(f"--samplers = {args.samplers}: a sampler is named twice")
    for flag, value, lo in (("--repeats", args.repeats, 1), ("--held-out-trials", args.held_out_trials, 1),
                            ("--checkpoints", args.checkpoints, 1)):
        if value < lo:
            fail(f"{flag} = {value}: must be at least {lo}")
    for flag, value in (("--delta", args.delta), ("--region-theta", args.region_theta),
                        ("--region-log10-rho", args.region_log_rho)):
        if not (math.isfinite(value) and value >= 0):
            fail(f"{flag} = {value}: must be a finite number >= 0")
    return args


def main(argv):
    args = parse_args(argv)
    optuna.logging.set_verbosity(optuna.logging.WARNING)
    warnings.filterwarnings("ignore", category=optuna.exceptions.ExperimentalWarning)  # ipop restarts
    try:
        info = swarmtune.protocol_info(args.protocol, trials=args.trials)
        held_info = swarmtune.protocol_info(args.protocol, trials=args.held_out_trials)
    except (ValueError, TypeError, OSError) as e:
        fail(str(e))
    cost = info["total_trials"]
    if args.budget < cost:
        fail(f"--budget = {args.budget}: must be at least one evaluation = {cost} simulations")
    if not info["common_random_numbers"]:
        print("optuna/compare.py: note: the protocol has common_random_numbers = false; held-out "
              "trials then depend on a point's place in compare's batches, so they are not the same "
              "trials as swarmtune compare's", file=sys.stderr)
    landscape = landscape_best(args.landscape) if args.landscape else None
    os.makedirs(args.out, exist_ok=True)
    bounds = swarmtune.gene_bounds()
    box = [tuple(bounds["theta"]), tuple(bounds["log10_rho"])]

    def in_region(theta, gene):
        return (abs(theta - PAPER_THETA) <= args.region_theta and
                abs(gene - PAPER_LOG_RHO) <= args.region_log_rho)

    started = time.monotonic()
    print(f"optuna: {len(args.names)} samplers x {args.repeats} repeats, budget {args.budget} "
          f"simulations ({cost} per evaluation); held-out {args.held_out_trials} trials per variant "
          f"at {args.checkpoints} checkpoints", file=sys.stderr)
    jobs = []   # (sampler index, repeat, log), repeat-major like compare's
    for r in range(args.repeats):
        for k, name in enumerate(args.names):
            t0 = time.monotonic()
            log = run_one(name, r, args, box, cost)
            jobs.append((k, r, log))
            print(f"  [{len(jobs)}/{len(args.names) * args.repeats}] optuna-{name} repeat {r}: "
                  f"{len(log)} evaluations, {time.monotonic() - t0:.0f} s", file=sys.stderr)
    training_wall = time.monotonic() - started

    # compare's llround: halves away from zero (Python's round() would go to even)
    checkpoints = [math.floor(args.budget * c / args.checkpoints + 0.5) for c in range(1, args.checkpoints + 1)]
    held_started = time.monotonic()
    held = {}   # (theta, rho) -> held-out fitness; a point chosen by several runs is simulated once
    best = []
    for _, _, log in jobs:
        best.append([best_at(log, c) for c in checkpoints])
        for b in best[-1]:
            if b is not None:
                key = (log[b]["theta"], log[b]["rho"])
                if key not in held:
                    held[key] = swarmtune.evaluate(
                        {"theta": key[0], "rho": key[1]}, protocol=args.protocol,
                        trials=args.held_out_trials, seed=args.seed, threads=args.threads,
                        engine=args.engine, round=0, stream="held_out")["fitness"]
    held_wall = time.monotonic() - held_started

    names = [f"optuna-{n}" for n in args.names]
    runs_csv = ("optimiser,repeat,start_theta,start_log10_rho,checkpoint,simulations,theta,"
                "log10_rho,rho,training_fitness,held_out_fitness,in_region\n")
    log_csv = "optimiser,repeat,index,phase,round,theta,log10_rho,fitness,valid,simulations,cumulative\n"
    value = [[[0.0] * args.repeats for _ in checkpoints] for _ in names]
    to_region = [[] for _ in names]
    final_region = [[] for _ in names]
    final_theta = [[] for _ in names]
    final_gene = [[] for _ in names]
    for j, (k, r, log) in enumerate(jobs):
        s_theta, s_gene = swarmtune.start_point(args.seed, r, box)
        for c, b in enumerate(best[j]):
            if b is None:
                continue
            e = log[b]
            h = held[(e["theta"], e["rho"])]
            value[k][c][r] = h
            runs_csv += row(names[k], r, s_theta, s_gene, c + 1, checkpoints[c], e["theta"],
                            e["log10_rho"], e["rho"], e["fitness"], h,
                            1 if in_region(e["theta"], e["log10_rho"]) else 0)
            if c + 1 == len(checkpoints):
                final_region[k].append(in_region(e["theta"], e["log10_rho"]))
                final_theta[k].append(e["theta"])
                final_gene[k].append(e["log10_rho"])
        reached, b = math.inf, None
        for i, e in enumerate(log):
            log_csv += row(names[k], r, i, e["phase"], e["round"], e["theta"], e["log10_rho"],
                           e["fitness"], 1 if e["valid"] else 0, e["simulations"], e["cumulative"])
            if e["valid"] and (b is None or e["fitness"] > log[b]["fitness"]):
                b = i
            if b is not None and math.isinf(reached) and in_region(log[b]["theta"], log[b]["log10_rho"]):
                reached = float(e["cumulative"])
        to_region[k].append(reached)

    q = swarmtune.quantile
    curve_csv = "optimiser,simulations,median,q1,q3,runs\n"
    for k, name in enumerate(names):
        for c, sims in enumerate(checkpoints):
            v = value[k][c]
            curve_csv += row(name, sims, q(v, 0.5), q(v, 0.25), q(v, 0.75), len(v))

    threshold = landscape["fitness"] - args.delta if landscape else float("nan")
    table_csv = ("optimiser,runs,median,q1,q3,iqr,share_within_delta,share_in_region_final,"
                 "reached_region,median_sims_to_region,median_theta,median_log10_rho\n")
    table_text = (f"{'optimiser':<18} {'median':>7} {'IQR':>15} {'within δ':>8} {'region':>8} "
                  f"{'reached':>8} {'sims→reg':>10} {'θ̃':>7} {'log ρ̃':>7}\n")
    table_json = []
    for k, name in enumerate(names):
        v = value[k][-1]
        med, q1, q3 = q(v, 0.5), q(v, 0.25), q(v, 0.75)
        within = sum(1 for x in v if landscape and x >= threshold)
        share = within / len(v) if landscape else float("nan")
        region = sum(final_region[k])
        reached = sum(0 if math.isinf(s) else 1 for s in to_region[k])
        med_sims = q(to_region[k], 0.5)
        region_share = region / args.repeats
        # No run with a valid evaluation by the last checkpoint: no median (swarmtune.quantile
        # refuses an empty list).
        mt, mg = (q(final_theta[k], 0.5), q(final_gene[k], 0.5)) if final_theta[k] else (math.nan, math.nan)
        table_csv += row(name, len(v), med, q1, q3, q3 - q1, share, region_share, reached, med_sims, mt, mg)
        table_text += (f"{name:<18} {med:>7.4f} [{q1:.4f},{q3:.4f}] "
                       f"{(f'{within}/{len(v)}' if landscape else '-'):>8} "
                       f"{f'{region}/{args.repeats}':>8} {f'{reached}/{args.repeats}':>8} "
                       f"{('never' if math.isinf(med_sims) else f'{med_sims:.0f}'):>10} {mt:>7.3f} {mg:>7.3f}\n")
        table_json.append({"optimiser": name, "median": med, "q1": q1, "q3": q3,
                           "share_within_delta": share if landscape else None,
                           "share_in_region_final": region_share, "reached_region": reached,
                           "median_sims_to_region": "never" if math.isinf(med_sims) else med_sims})

    tests_csv, tests_text = paired_tests(swarmtune, names, [v[-1] for v in value])

    training_sims = sum(log[-1]["cumulative"] if log else 0 for _, _, log in jobs)
    held_sims = len(held) * held_info["total_trials"]
    summary = {
        "optimisers": names, "budget": args.budget, "repeats": args.repeats,
        "simulations_per_evaluation": cost, "held_out_trials_per_variant": args.held_out_trials,
        "checkpoints": checkpoints, "seed": args.seed, "engine": args.engine,
        "threads": args.threads, "noise": args.noise, "driver": "optuna " + optuna.__version__,
        "search_space": "theta and log10_rho rescaled to [0, 1] each",
        "region": {"theta": PAPER_THETA, "log10_rho": PAPER_LOG_RHO,
                   "half_width_theta": args.region_theta, "half_width_log10_rho": args.region_log_rho},
        "delta": args.delta, "training_simulations": training_sims, "held_out_simulations": held_sims,
        "wall_s": time.monotonic() - started, "training_wall_s": training_wall,
        "held_out_wall_s": held_wall, "table": table_json}
    if landscape:
        summary["landscape"] = {"file": args.landscape, "best_fitness": landscape["fitness"],
                                "best_theta": landscape["theta"],
                                "best_log10_rho": landscape["log10_rho"]}
    print(f"final held-out best-so-far at {args.budget} simulations ({args.repeats} runs each):\n"
          + table_text + "\npaired Wilcoxon signed-rank tests, Holm-corrected:\n" + tests_text
          + f"\n{training_sims} training + {held_sims} held-out simulations in "
            f"{summary['wall_s']:.0f} s; {args.out}/", flush=True)
    files = {"runs.csv": runs_csv, "evaluations.csv": log_csv, "curve.csv": curve_csv,
             "table.csv": table_csv, "tests.csv": tests_csv,
             "compare.json": json.dumps(summary, indent=2) + "\n",
             "table.txt": table_text + "\n" + tests_text}
    for name, text in files.items():   # atomically, as swarmtune writes its files
        path = os.path.join(args.out, name)
        with open(path + ".tmp", "w") as f:
            f.write(text)
        os.replace(path + ".tmp", path)
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
