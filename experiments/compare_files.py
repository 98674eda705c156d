"""What the Python comparison drivers (optuna/compare.py, compare_join.py) write the way
`swarmtune compare` writes it: numbers in the CSVs, and the paired tests over every pair of
optimisers. The statistics come from the swarmtune module (the same C++ functions as compare's);
pass the imported module in."""
import math


def num(x):
    """A float as swarmtune's CSVs print it (fmt's shortest round-trip form: 1 not 1.0)."""
    if isinstance(x, float):
        if math.isnan(x):
            return "nan"
        if math.isinf(x):
            return "inf" if x > 0 else "-inf"
        text = repr(x)
        return text[:-2] if text.endswith(".0") else text
    return str(x)


def row(*cells):
    return ",".join(num(c) for c in cells) + "\n"


def paired_tests(swarmtune, names, finals):
    """Exact Wilcoxon signed-rank tests on the paired final values of every pair (finals[k][r]:
    optimiser k, repeat r), Holm-corrected over all pairs: (tests.csv, the text table)."""
    q = swarmtune.quantile
    tests, ps = [], []
    for a in range(len(names)):
        for b in range(a + 1, len(names)):
            diff = [x - y for x, y in zip(finals[a], finals[b])]
            w = swarmtune.wilcoxon(finals[a], finals[b])
            tests.append((a, b, w, q(diff, 0.5)))
            ps.append(w["p"])
    adjusted = swarmtune.holm(ps) if ps else []
    csv_text = "optimiser_a,optimiser_b,median_difference,n,zeros,w_plus,w_minus,w,p,p_holm,method\n"
    text = f"{'a':<18} {'b':<18} {'med(a−b)':>9} {'n':>3} {'W':>6} {'p':>8} {'p_holm':>8}\n"
    for (a, b, w, md), p_holm in zip(tests, adjusted):
        csv_text += row(names[a], names[b], md, w["n"], w["zeros"], w["w_plus"], w["w_minus"],
                        w["w"], w["p"], p_holm, w["method"])
        text += (f"{names[a]:<18} {names[b]:<18} {md:>9.4f} {w['n']:>3} {w['w']:>6.1f} "
                 f"{w['p']:>8.4f} {p_holm:>8.4f}\n")
    return csv_text, text
