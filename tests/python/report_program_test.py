#!/usr/bin/python3
"""experiments/report.py on a program's runs (--objective-command): evolve, refine (LN_SBPLX) and
compare run tests/support/mixed_objective.py over tests/support/mixed_space.toml (reals x and y, an
integer n, a categorical kind; no theta or rho), and each report page, loaded in headless Chromium,
speaks the space's names only: the answer as a table of x, y, n, kind with best.json's values (kind
as its text), the charts' data blocks by those names, the points drawn over x and y (or the two
--axes names, passed on by `swarmtune report`), a fitness axis titled "fitness", and nothing of the
paper's controller (no θ, ρ, theta, rho, nor its (1, 600)). A space of one log-scaled parameter is
drawn as fitness against it, on a log axis. A bad --axes, or a categorical given a log scale, is
refused with one line naming the file, the value and what is allowed, exit status 2.

    /usr/bin/python3 tests/python/report_program_test.py

Environment as tests/python/report_test.py (whose helpers it uses). Exits 0 on success, 1 on a
failure, 77 (skipped, saying why) without Chromium, plotly or the binary.
"""
import json
import os
import re
import shutil
import subprocess
import sys
import tempfile
import unittest

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import report_test as rt  # noqa: E402  (its helpers: the binary, report.py, Chromium, the data blocks)

PROGRAM = os.path.join(rt.SOURCE, "tests", "support", "mixed_objective.py")
SPACE = os.path.join(rt.SOURCE, "tests", "support", "mixed_space.toml")
NAMES = ["x", "y", "n", "kind"]
PAPER_WORDS = ["θ", "ρ", "theta", "rho", "(1, 600)"]


def swarmtune(*argv):
    done = subprocess.run([rt.BINARY, *argv, "--threads", "1"], capture_output=True, text=True, timeout=120)
    if done.returncode != 0:
        raise AssertionError(f"swarmtune {' '.join(argv)} exited {done.returncode}: {done.stderr}")


def program(command=PROGRAM, space=SPACE):
    return ["--objective-command", command, "--space", space]


def without_plotly(dom):
    """The page's DOM less the embedded plotly.js (whose source names polar charts' theta)."""
    start = dom.index("/* plotly.js, from python3-plotly")
    return dom[:start] + dom[dom.index("</script>", start):]


def figure(page, chart):
    """The plotly figure (data, layout) a page's chart is drawn from, as its script holds it."""
    m = re.search(r'<section class="chart-block" id="section-' + re.escape(chart) + r'">.*?var f = (\{.*?\});\n'
                  r"Plotly\.newPlot", page, re.S)
    if not m:
        raise AssertionError(f"no figure for chart-{chart} in the page")
    return json.loads(m.group(1))


def axis_titles(dom, chart):
    """The x and y axis titles plotly drew in a chart's SVG."""
    part = rt.chart_dom(dom, chart)
    return [re.search(r'<text class="' + axis + r'title"[^>]*>(.*?)</text>', part, re.S).group(1)
            for axis in ("x", "y")]


class ProgramReport(unittest.TestCase):
    @classmethod
    def setUpClass(cls):
        cls.dir = {k: os.path.join(rt.WORK, k) for k in ("evolve", "refine", "compare", "one")}
        swarmtune("evolve", *program(), "--population", "8", "--generations", "3", "--held-out-trials", "2",
                  "--reevaluate-top", "3", "--hall-of-fame", "2", "--quiet", "--out", cls.dir["evolve"])
        swarmtune("refine", *program(), "--algorithm", "LN_SBPLX", "--budget", "30", "--held-out-trials", "2",
                  "--start", "x=1,kind=c", "--quiet", "--out", cls.dir["refine"])
        swarmtune("compare", *program(), "--optimisers", "ga,LN_SBPLX", "--budget", "24", "--repeats", "2",
                  "--held-out-trials", "2", "--checkpoints", "1", "--ga-population", "8", "--out", cls.dir["compare"])
        # One parameter, log-scaled: a program of its own, its top at w = 100.
        one_space = os.path.join(rt.WORK, "one_space.toml")
        with open(one_space, "w") as f:
            f.write('[[parameters]]\nname = "w"\nrange = [0.01, 10000.0]\nscale = "log"\ndefault = 1.0\n')
        one_program = os.path.join(rt.WORK, "one_objective.py")
        with open(one_program, "w") as f:
            f.write("#!/usr/bin/python3\nimport math, sys\na = dict(zip(sys.argv[1::2], sys.argv[2::2]))\n"
                    "print(-(math.log10(float(a['--w'])) - 2) ** 2)\n")
        os.chmod(one_program, 0o755)
        swarmtune("evolve", *program(one_program, one_space), "--population", "6", "--generations", "2",
                  "--held-out-trials", "1", "--reevaluate-top", "2", "--hall-of-fame", "2", "--quiet",
                  "--out", cls.dir["one"])
        cls.best = {}
        for kind in ("evolve", "refine", "one"):
            with open(os.path.join(cls.dir[kind], "best.json")) as f:
                cls.best[kind] = json.load(f)
        cls.pages, cls.doms = {}, {}
        for kind in ("evolve", "refine", "compare", "one"):
            done = rt.report(cls.dir[kind])
            if done.returncode != 0:
                raise AssertionError(f"report.py {cls.dir[kind]} exited {done.returncode}: {done.stderr}")
            with open(done.stdout.strip()) as f:
                cls.pages[kind] = f.read()
            if kind != "one":  # Chromium takes seconds a page: the three kinds of page are drawn
                cls.doms[kind] = rt.dump_dom(done.stdout.strip())
        # --axes y,n through the command, which passes it on to report.py.
        page = os.path.join(rt.WORK, "evolve-y-n.html")
        done = subprocess.run([rt.BINARY, "report", cls.dir["evolve"], "--axes", "y,n", "--out", page],
                              capture_output=True, text=True, timeout=120)
        if done.returncode != 0:
            raise AssertionError(f"swarmtune report --axes y,n exited {done.returncode}: {done.stderr}")
        with open(page) as f:
            cls.pages["axes"] = f.read()

    def answer(self, dom):
        """The answer table's rows: name -> (data-value, shown text)."""
        table = re.search(r'<table id="answer-parameters">(.*?)</table>', dom, re.S).group(1)
        rows = re.findall(r'<tr data-parameter="([^"]*)"><th>([^<]*)</th><td[^>]*><span id="answer-parameter-\1" '
                          r'data-value="([^"]*)">([^<]*)</span>', table)
        return {name: (value, text) for name, shown, value, text in rows if name == shown}

    def assert_value(self, dom, point):
        answer = self.answer(dom)
        self.assertEqual(list(answer), NAMES)
        for name in ("x", "y", "n"):
            self.assertEqual(float(answer[name][0]), point[name], name)
        self.assertEqual(answer["n"][1], str(int(point["n"])))  # an integer shown whole
        self.assertEqual(answer["kind"], (point["kind"], point["kind"]))  # a categorical as its text

    def test_no_word_of_the_paper_on_any_page(self):
        for kind, dom in [(f"{k} (page)", v) for k, v in self.pages.items()] + list(self.doms.items()):
            text = without_plotly(dom)
            for word in PAPER_WORDS:
                self.assertNotIn(word.lower(), text.lower(), f"{kind}: {word!r} on the page")
            self.assertNotIn("n·(1−s/T)", text, kind)

    def test_evolve_answer_hall_of_fame_and_charts_use_the_spaces_names(self):
        dom, best = self.doms["evolve"], self.best["evolve"]
        self.assert_value(dom, best)
        self.assertEqual(float(rt.element(dom, "answer-fitness")[0]), best["fitness"])
        header = re.search(r'<table id="hall-of-fame"><thead><tr>(.*?)</tr>', dom, re.S).group(1)
        self.assertEqual(re.findall(r"<th>([^<]*)</th>", header)[1:5], NAMES)
        with open(os.path.join(self.dir["evolve"], "evaluations.jsonl")) as f:
            train = [e for e in map(json.loads, f) if e["phase"] == "train"]
        population = rt.data_block(dom, "population")
        self.assertEqual((population["mode"], population["axes"]), ("points", ["x", "y"]))
        self.assertEqual(list(population["values"]), NAMES)
        self.assertEqual(population["values"]["kind"], [e["kind"] for e in train])
        self.assertEqual(population["values"]["x"], [e["x"] for e in train])
        self.assertEqual(axis_titles(dom, "population"), ["x", "y"])
        genes = rt.data_block(dom, "genes")
        self.assertEqual((genes["parameters"], list(genes["values"])), (NAMES, NAMES))
        # kind's row: its choices at their positions, a, b, c
        part = rt.chart_dom(dom, "genes")
        self.assertEqual(re.findall(r'<text class="y\d*title"[^>]*>([^<]*)</text>', part), NAMES)
        ticks = re.findall(r'<g class="y4tick"><text[^>]*data-unformatted="([^"]*)"', part)
        self.assertEqual(ticks, ["a", "b", "c"])  # kind's choices at their positions
        self.assertEqual(list(rt.data_block(dom, "held-out")["values"]), NAMES)
        self.assertEqual(axis_titles(dom, "fitness")[1], "fitness")
        self.assertIn("mixed_objective.py</code> (--objective-command)", dom)

    def test_axes_draws_the_two_named_parameters(self):
        page = self.pages["axes"]
        population = rt.data_block(page, "population")
        self.assertEqual(population["axes"], ["y", "n"])
        layout = figure(page, "population")["layout"]
        self.assertEqual((layout["xaxis"]["title"]["text"], layout["yaxis"]["title"]["text"]), ("y", "n"))
        x, y = figure(page, "population")["data"][0]["x"], figure(page, "population")["data"][0]["y"]
        self.assertEqual((x, y), (population["values"]["y"], population["values"]["n"]))
        self.assertIn("The population over (y, n)", page)

    def test_refine_answer_start_and_points_use_the_spaces_names(self):
        dom, best = self.doms["refine"], self.best["refine"]
        self.assert_value(dom, best)
        self.assertIn("Started from x = 1, y = 0, n = 1, kind = c.", dom)
        points = rt.data_block(dom, "refine-points")
        self.assertEqual((points["axes"], list(points["values"])), (["x", "y"], NAMES))
        with open(os.path.join(self.dir["refine"], "evaluations.csv")) as f:
            self.assertEqual(points["values"]["kind"], [r["kind"] for r in rt.csv.DictReader(f)])
        self.assertEqual(axis_titles(dom, "refine-points"), ["x", "y"])
        self.assertEqual(axis_titles(dom, "refine-curve")[1], "fitness")

    def test_compare_answers_and_tables_use_the_spaces_names(self):
        dom = self.doms["compare"]
        runs = rt.read_csv(os.path.join(self.dir["compare"], "runs.csv"))
        leader = re.search(r'<span id="answer-optimiser">([^<]*)</span>', dom).group(1)
        top = max((r for r in runs if r["optimiser"] == leader), key=lambda r: float(r["held_out_fitness"]))
        answer = self.answer(dom)
        self.assertEqual(list(answer), NAMES)
        self.assertEqual(float(answer["x"][0]), float(top["x"]))
        self.assertEqual(answer["kind"][0], top["kind"])
        ended = rt.data_block(dom, "compare-answers")
        self.assertEqual((ended["axes"], ended["parameters"]), (["x", "y"], NAMES))
        self.assertEqual(list(ended["optimisers"]), ["ga", "LN_SBPLX"])
        self.assertEqual(list(ended["optimisers"]["ga"]["values"]), NAMES)
        self.assertEqual(axis_titles(dom, "compare-answers"), ["x", "y"])
        self.assertEqual(axis_titles(dom, "compare-curve")[1], "held-out fitness")
        self.assertIn("<th>median_n</th>", dom)

    def test_one_log_scaled_parameter_is_fitness_against_it_on_a_log_axis(self):
        page = self.pages["one"]
        self.assertEqual(float(rt.element(page, "answer-parameter-w")[0]), self.best["one"]["w"])
        population = rt.data_block(page, "population")
        self.assertEqual((population["axes"], list(population["values"])), (["w"], ["w"]))
        points = figure(page, "population")
        self.assertEqual((points["data"][0]["x"], points["data"][0]["y"]), (population["values"]["w"],
                                                                            population["fitness"]))
        layout = points["layout"]
        self.assertEqual(layout["xaxis"]["type"], "log")
        self.assertEqual((layout["xaxis"]["title"]["text"], layout["yaxis"]["title"]["text"]),
                         ("w  (log axis)", "fitness (training)"))
        self.assertEqual(figure(page, "genes")["layout"]["yaxis"]["type"], "log")
        self.assertIn("The population along w", page)

    def refused(self, argv, *parts):
        done = rt.report(*argv)
        self.assertEqual(done.returncode, 2, done.stdout + done.stderr)
        lines = done.stderr.strip().splitlines()
        self.assertEqual(len(lines), 1, done.stderr)
        self.assertTrue(lines[0].startswith("report.py: "), lines[0])
        for part in parts:
            self.assertIn(part, lines[0])
        return lines[0]

    def test_bad_axes_and_a_categorical_on_a_log_scale_are_refused_naming_them(self):
        config = os.path.join(self.dir["evolve"], "config.toml")
        out = ["--out", os.path.join(rt.WORK, "refused.html")]
        self.refused([self.dir["evolve"], "--axes", "x,z", *out], config + ": --axes x,z: no parameter 'z'",
                     "(names: x, y, n, kind)")
        self.refused([self.dir["evolve"], "--axes", "y,y", *out], "--axes y,y: the same parameter twice")
        self.refused([self.dir["evolve"], "--axes", "x,y,n", *out], "give NAME,NAME", "x, y, n, kind")
        self.refused([self.dir["refine"], "--axes", "theta,rho", *out], os.path.join(self.dir["refine"], "best.json"),
                     "no parameter 'theta'")
        self.refused([self.dir["compare"], "--axes", "kind,w", *out], "compare-settings.json", "no parameter 'w'")
        bad = os.path.join(rt.WORK, "log-kind")
        shutil.copytree(self.dir["evolve"], bad, ignore=shutil.ignore_patterns("report.html"))
        with open(os.path.join(bad, "config.toml")) as f:
            text = f.read()
        with open(os.path.join(bad, "config.toml"), "w") as f:
            f.write(text.replace('type = "categorical"\n', 'type = "categorical"\nscale = "log"\n'))
        self.refused([bad], os.path.join(bad, "config.toml") + ': parameters[3] (kind).scale = "log"',
                     "allowed: linear")
        self.assertFalse(os.path.exists(os.path.join(bad, "report.html")))
        # --axes names a program's parameters: the paper's run is drawn over its own two.
        paper = os.path.join(rt.WORK, "paper-refine")
        os.makedirs(paper)
        with open(os.path.join(paper, "best.json"), "w") as f:
            json.dump({"algorithm": "LN_SBPLX", "theta": 1.0, "rho": 600.0, "fitness": 0.5}, f)
        with open(os.path.join(paper, "evaluations.csv"), "w") as f:
            f.write("index,phase,round,theta,log10_rho,rho,fitness,valid,simulations,cumulative\n")
        self.refused([paper, "--axes", "x,y", *out], paper + ": --axes x,y: for a program's run")


def main():
    for path, why in ((rt.BINARY, "the swarmtune binary"), (rt.CHROMIUM, "chromium (Debian's `chromium`)"),
                      (rt.PYTHON, "the Python that runs report.py")):
        if not os.access(path, os.X_OK):
            print(f"report_program_test: SKIPPED: no {why} at {path}")
            return rt.SKIP
    if subprocess.run([rt.PYTHON, "-c", "import numpy, plotly"], capture_output=True).returncode != 0:
        print(f"report_program_test: SKIPPED: {rt.PYTHON} has no numpy or plotly (Debian's python3-plotly)")
        return rt.SKIP
    rt.WORK = tempfile.mkdtemp(prefix="report_program_test-")
    try:
        result = unittest.main(argv=[sys.argv[0]], exit=False, verbosity=2)
    finally:
        shutil.rmtree(rt.WORK, ignore_errors=True)
    return 0 if result.result.wasSuccessful() else 1


if __name__ == "__main__":
    sys.exit(main())
