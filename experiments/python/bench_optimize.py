#!/usr/bin/python3
"""Evaluations per second of swarmtune.optimize and swarmtune.AskTell on a trivial callable,
beside Optuna's TPE ask/tell on the same function (results/PERFORMANCE.md, "The Python API").

    PYTHONPATH=build/experiments/python /usr/bin/python3 experiments/python/bench_optimize.py [--repeats 3]

The function is f(p) = -(p['x'] - 1)**2 over x in [-5, 5], maximised; each row is the median of
--repeats runs of its budget, timed around the whole call (the optimiser's own work and the calls
of f). Optuna is skipped, saying so, where it cannot be imported.
"""
import argparse
import statistics
import time

import swarmtune

SPACE = {"x": (-5.0, 5.0)}


def f(p):
    return -(p["x"] - 1.0) ** 2


def timed(run, repeats):
    """(median seconds, evaluations, best value) over `repeats` runs."""
    times, result = [], None
    for _ in range(repeats):
        started = time.perf_counter()
        result = run()
        times.append(time.perf_counter() - started)
    return statistics.median(times), result[0], result[1]


def optimize(optimizer, budget):
    def run():
        r = swarmtune.optimize(f, SPACE, optimizer=optimizer, budget=budget, seed=1)
        return r["evaluations"], r["value"]
    return run


def ask_tell(optimizer, budget):
    def run():
        opt = swarmtune.AskTell(SPACE, optimizer=optimizer, budget=budget, seed=1)
        while (p := opt.ask()) is not None:
            opt.tell(p, f(p))
        return opt.evaluations, opt.best["value"]
    return run


def optuna_tpe(budget):
    import optuna
    optuna.logging.set_verbosity(optuna.logging.WARNING)

    def run():
        study = optuna.create_study(direction="maximize", sampler=optuna.samplers.TPESampler(seed=1))
        for _ in range(budget):
            trial = study.ask()
            study.tell(trial, f({"x": trial.suggest_float("x", -5.0, 5.0)}))
        return len(study.trials), study.best_value
    return run


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeats", type=int, default=3)
    parser.add_argument("--budget", type=int, default=100_000, help="evaluations for swarmtune's rows")
    parser.add_argument("--optuna-budget", type=int, default=1000, help="evaluations for Optuna's rows")
    args = parser.parse_args()
    rows = [("optimize, ga", optimize("ga", args.budget)),
            ("optimize, cmaes", optimize("cmaes", args.budget)),
            ("optimize, LN_SBPLX", optimize("LN_SBPLX", args.budget)),
            ("AskTell, ga", ask_tell("ga", args.budget)),
            ("AskTell, cmaes", ask_tell("cmaes", args.budget // 10))]
    try:
        import optuna  # noqa: F401
        rows += [("optuna TPESampler ask/tell (in process)", optuna_tpe(args.optuna_budget)),
                 ("optimize, optuna-tpe (its child process)", optimize("optuna-tpe", args.optuna_budget))]
    except ImportError:
        print("(Optuna cannot be imported by this Python: its rows are left out)")
    print(f"| what | evaluations | median s of {args.repeats} | evaluations/s | best f |")
    print("|---|---|---|---|---|")
    for name, run in rows:
        seconds, evaluations, best = timed(run, args.repeats)
        print(f"| {name} | {evaluations} | {seconds:.3f} | {evaluations / seconds:,.0f} | {best:.3g} |", flush=True)


if __name__ == "__main__":
    main()
