#!/usr/bin/python3
"""Sensitivity of the paper's results to the simulator choices the paper leaves open.

For each setting (IR detection range, avoidance threshold, avoidance manoeuvre length, and the
stages from the old simulator to the current one) this measures, with `swarmtune`:
  - Figure 4A's target share: 100 trials, 0.25 m target vs 0.45 m, theta = 1, rho = 600;
  - the paper protocol's fitness at (1, 600) with its share per variant (50 + 50 trials);
  - the capacity of the 0.25 m target (robots on it after 1 h, group released off it, theta = 0);
  - the crowded reference c_ref (events per 30 s window with the 10 robots on the full target),
    which sets the D convention of that setting (the paper: D ~ 1 on a crowded resource), so
    rho = 600 means the same thing in every row.
Defaults are chosen from the paper and e-puck data first (docs/simulator.md); this table only
shows what follows from other choices. Usage:
  results/fidelity/fidelity_sweep.py BUILD/experiments/swarmtune OUT_DIR [--quick]
"""
import csv
import json
import math
import os
import subprocess
import sys
import tempfile

ENKI = dict(m=3731.0, x0=0.3, c=0.7)   # Enki's e-puck IR model, x in cm (README.md)
DIST_CM = [0, 0.5, 1, 1.5, 2, 2.5, 3, 4, 5, 6, 7, 8, 9, 10, 11, 12]
OLD_TABLE = ([0.0, 0.005, 0.01, 0.015, 0.02, 0.03, 0.04, 0.05, 0.06], [3700, 2600, 1700, 1100, 700, 300, 120, 40, 0])


def enki(x_cm):
    if x_cm < ENKI["x0"]:
        return ENKI["m"]
    return ENKI["m"] * (ENKI["c"] - ENKI["x0"] ** 2) / (x_cm * x_cm - 2 * ENKI["x0"] * x_cm + ENKI["c"])


def table(range_cm):
    """Enki's response sampled up to range_cm, then 0 just past it."""
    d = [x for x in DIST_CM if x <= range_cm]
    if d[-1] != range_cm:
        d.append(range_cm)
    dist = [x / 100 for x in d] + [range_cm / 100 + 0.0005]
    read = [round(enki(x)) for x in d] + [0]
    return dist, read


def toml_list(v):
    return "[" + ", ".join(repr(x) for x in v) + "]"


def scenario_block(s):
    """TOML lines of the [sensors] and [controller] overrides of setting s."""
    sensors = [f"ir_distance = {toml_list(s['dist'])}", f"ir_reading = {toml_list(s['read'])}",
               f"ir_threshold = {s['threshold']}"]
    controller = [f"avoid_duration = {s['avoid']}"]
    if s.get("c_ref"):
        controller += ['density = "fixed_reference"', f"c_ref = {s['c_ref']}"]
    elif s.get("events_max"):
        controller += ['density = "events_max"']
    return sensors, controller


def protocol(s, variants):
    sensors, controller = scenario_block(s)
    out = ['name = "fidelity"', "common_random_numbers = true", "[choice]", "quorum = 0.5", 'episode = "longest"',
           "[scenario]", "robots = 10", "arena_radius = 1.0", "duration = 3600.0", "sample_period = 1.0",
           "[scenario.sensors]"] + sensors + ["[scenario.controller]", "theta = 1.0", "rho = 600.0"] + controller
    for name, trials, other in variants:
        out += ["[[variants]]", f'name = "{name}"', f"trials = {trials}", "[[variants.resources]]", "radius = 0.25",
                "target = true", "[[variants.resources]]", f"radius = {other}"]
    return "\n".join(out) + "\n"


def scenario(s, radii, robots=10, theta=1.0):
    sensors, controller = scenario_block(s)
    out = ['name = "fidelity"', f"robots = {robots}", "arena_radius = 1.0", "duration = 3600.0", "[sensors]"] + sensors
    out += ["[controller]", f"theta = {theta}", "rho = 600.0"] + controller
    for i, r in enumerate(radii):
        out += ["[[resources]]", f"radius = {r}", f"target = {'true' if i == 0 else 'false'}"]
    return "\n".join(out) + "\n"


def run(args):
    return subprocess.run(args, check=True, capture_output=True, text=True).stdout


def measure(binary, s, tmp, trials):
    path = os.path.join(tmp, "s.toml")
    # The crowded reference of this setting: calibrate's mean events for 10 robots on the target.
    with open(path, "w") as f:
        f.write(scenario(s, [0.25, 0.45]))
    cal = os.path.join(tmp, "cal.csv")
    run([binary, "calibrate", path, "--windows", "20", "--runs", "5", "--out", cal])
    with open(cal) as f:
        rows = [r for r in csv.DictReader(f) if r["resource"] == "0" and r["robots"] == "10"]
    crowded = float(rows[0]["mean_events"])
    if s.get("convention") == "crowded":
        s = dict(s, c_ref=round(crowded, 2))
    out = {"crowded_events": crowded, "c_ref": s.get("c_ref")}
    with open(path, "w") as f:
        f.write(protocol(s, [("fig4a", trials, 0.45)]))
    e = json.loads(run([binary, "evaluate", path, "--theta", "1", "--rho", "600", "--json"]))
    out["fig4a_target_share"] = e["c"]
    out["fig4a_n"] = e["n"]
    with open(path, "w") as f:
        f.write(protocol(s, [("larger", trials // 2, 0.3), ("smaller", trials // 2, 0.2)]))
    e = json.loads(run([binary, "evaluate", path, "--theta", "1", "--rho", "600", "--json"]))
    out["protocol_fitness"] = e["fitness"]
    for v in e["variants"]:
        out[f"share_vs_{v['name']}"] = v["c"]
    with open(path, "w") as f:
        f.write(scenario(s, [0.25]))
    capcsv = os.path.join(tmp, "cap.csv")
    run([binary, "capacity", path, "--radii", "0.2,0.25,0.3", "--runs", "5", "--out", capcsv])
    with open(capcsv) as f:
        for r in csv.DictReader(f):
            out[f"capacity_{r['radius']}"] = float(r["filled"])
    return out


def settings():
    base = dict(avoid=1.0, convention="crowded")
    d10, r10 = table(10)
    yield dict(base, group="stage", label="main a9b40c1 sensors, events/e_max, full U-turn", dist=OLD_TABLE[0],
               read=OLD_TABLE[1], threshold=300.0, convention=None, events_max=True)
    yield dict(base, group="stage", label="e-puck sensors (10 cm), events/e_max", dist=d10, read=r10,
               threshold=round(enki(10)), convention=None, events_max=True)
    yield dict(base, group="stage", label="e-puck sensors (10 cm), crowded D (default)", dist=d10, read=r10,
               threshold=round(enki(10)))
    for rng in (4, 6, 8, 12):
        d, r = table(rng)
        yield dict(base, group="detection range (threshold = reading at the range)", label=f"{rng} cm", dist=d,
                   read=r, threshold=round(enki(rng)))
    for cm in (3, 5, 7):
        yield dict(base, group="avoidance threshold (range 10 cm)", label=f"{round(enki(cm))} (≈ {cm} cm)", dist=d10,
                   read=r10, threshold=round(enki(cm)))
    for avoid in (0.5, 2.0):
        yield dict(base, group="avoidance manoeuvre", label=f"{avoid} s", dist=d10, read=r10,
                   threshold=round(enki(10)), avoid=avoid)


def main():
    if len(sys.argv) < 3:
        sys.exit(__doc__)
    binary, out_dir = sys.argv[1], sys.argv[2]
    quick = "--quick" in sys.argv
    trials = 10 if quick else 100
    os.makedirs(out_dir, exist_ok=True)
    rows = []
    with tempfile.TemporaryDirectory() as tmp:
        for s in settings():
            if quick and len(rows) >= 2:
                break
            m = measure(binary, s, tmp, trials)
            row = {"group": s["group"], "setting": s["label"], "threshold": s["threshold"],
                   "range_cm": round(100 * s["dist"][-1]), "avoid_s": s["avoid"], **m}
            rows.append(row)
            print(json.dumps(row), flush=True)
    keys = list(rows[0].keys())
    for r in rows:
        for k in r:
            if k not in keys:
                keys.append(k)
    tmp_path = os.path.join(out_dir, "sensitivity.csv.tmp")
    with open(tmp_path, "w", newline="") as f:
        w = csv.DictWriter(f, fieldnames=keys)
        w.writeheader()
        w.writerows(rows)
    os.replace(tmp_path, os.path.join(out_dir, "sensitivity.csv"))
    lines = ["| group | setting | crowded events | Fig 4A target share | fitness (1, 600) | share vs 0.3 m | "
             "share vs 0.2 m | capacity 0.2 / 0.25 / 0.3 m |", "|---|---|---|---|---|---|---|---|"]
    for r in rows:
        lines.append(f"| {r['group']} | {r['setting']} | {r['crowded_events']:.1f} | {r['fig4a_target_share']:.2f} | "
                     f"{r['protocol_fitness']:.3f} | {r.get('share_vs_larger', math.nan):.2f} | "
                     f"{r.get('share_vs_smaller', math.nan):.2f} | {r.get('capacity_0.2', math.nan):.1f} / "
                     f"{r.get('capacity_0.25', math.nan):.1f} / {r.get('capacity_0.3', math.nan):.1f} |")
    tmp_path = os.path.join(out_dir, "sensitivity.md.tmp")
    with open(tmp_path, "w") as f:
        f.write("\n".join(lines) + "\n")
    os.replace(tmp_path, os.path.join(out_dir, "sensitivity.md"))
    print("\n".join(lines))


if __name__ == "__main__":
    main()
