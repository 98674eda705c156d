#!/usr/bin/python3
"""experiments/report.py end to end: a small evolve (with its replay), refine, compare and landscape
folder made by the swarmtune binary, one report page for each, and each page loaded in headless
Chromium: every chart drawn by plotly (an SVG with its traces: as many markers as the data block
says), the numbers on the page equal to the run's files (the answer to best.json, the fitness chart
to generations.csv, the landscape's maximum to landscape.csv, the curves to curve.csv), nothing
loaded from outside the page, and plotly.js embedded once. Also: a big synthetic evolve folder is
subsampled and drawn as a density, and an empty folder, bad JSON and a CSV without its columns are
each refused with one line naming the file, exit status 2 and no page.

    /usr/bin/python3 tests/python/report_test.py

Environment: SWARMTUNE_BINARY (default SOURCE/build/experiments/swarmtune), SWARMTUNE_SOURCE_DIR
(default: the checkout holding this file), SWARMTUNE_CHROMIUM (default /usr/bin/chromium),
SWARMTUNE_REPORT_PYTHON (the Python that runs report.py, default /usr/bin/python3). Exits 0 on
success, 1 on a failure, 77 (skipped, saying why) without Chromium, plotly or the binary.
"""
import csv
import gzip
import json
import os
import re
import shutil
import subprocess
import sys
import tempfile
import unittest
from html.parser import HTMLParser

SKIP = 77
HERE = os.path.dirname(os.path.abspath(__file__))
SOURCE = os.environ.get("SWARMTUNE_SOURCE_DIR", os.path.dirname(os.path.dirname(HERE)))
BINARY = os.environ.get("SWARMTUNE_BINARY", os.path.join(SOURCE, "build", "experiments", "swarmtune"))
CHROMIUM = os.environ.get("SWARMTUNE_CHROMIUM", "/usr/bin/chromium")
PYTHON = os.environ.get("SWARMTUNE_REPORT_PYTHON", "/usr/bin/python3")
REPORT = os.path.join(SOURCE, "experiments", "report.py")
PROTOCOL = os.path.join(SOURCE, "tests", "support", "small_protocol.toml")  # 6 robots for 300 s
WORK = None  # the temporary folder, made in main()


def swarmtune(*argv):
    """One run of the binary, on one thread (simulate has a single one anyway)."""
    threads = [] if argv[0] == "simulate" else ["--threads", "1"]
    done = subprocess.run([BINARY, *argv, *threads], capture_output=True, text=True, timeout=120)
    if done.returncode != 0:
        raise AssertionError(f"swarmtune {' '.join(argv)} exited {done.returncode}: {done.stderr}")


def report(*argv):
    return subprocess.run([PYTHON, REPORT, *argv], capture_output=True, text=True, timeout=120)


def read_csv(path):
    with open(path, newline="") as f:
        return list(csv.DictReader(f))


def dump_dom(page):
    """The page's DOM once its scripts have run, from headless Chromium."""
    profile = tempfile.mkdtemp(dir=WORK, prefix="chromium-")
    # --no-sandbox: CI runs as root; --disable-dev-shm-usage: containers have a small /dev/shm.
    done = subprocess.run([CHROMIUM, "--headless", "--no-sandbox", "--disable-gpu", "--disable-dev-shm-usage",
                           "--virtual-time-budget=10000", f"--user-data-dir={profile}", "--window-size=1200,2000",
                           "--dump-dom", "file://" + os.path.abspath(page)],
                          capture_output=True, text=True, timeout=180)
    if done.returncode != 0 or "</html>" not in done.stdout:
        raise AssertionError(f"chromium exited {done.returncode} on {page}:\n{done.stderr[-2000:]}")
    return done.stdout


def data_block(text, name):
    """The JSON of a page's <script type="application/json" id="data-NAME"> block."""
    found = re.findall(r"<script type=[\"']application/json[\"'] id=[\"']data-" + re.escape(name)
                       + r"[\"']>(.*?)</script>", text, re.S)
    if len(found) != 1:
        raise AssertionError(f"{len(found)} data-{name} blocks in the page")
    return json.loads(found[0])


def element(text, id_):
    """(data-value, text) of the element with that id."""
    m = re.search(r"<span id=[\"']" + re.escape(id_) + r"[\"'] data-value=[\"']([^\"']*)[\"']>([^<]*)<", text)
    if not m:
        raise AssertionError(f"no element id={id_} in the page")
    return m.group(1), m.group(2)


def chart_dom(dom, name):
    """The rendered chart's part of the DOM: from its div to the end of its section."""
    m = re.search(r"<div[^>]* id=\"chart-" + re.escape(name) + r"\"[^>]*>", dom)
    if not m:
        raise AssertionError(f"no chart-{name} div in the DOM")
    end = dom.find("</section>", m.end())
    return dom[m.start():end]


class Resources(HTMLParser):
    """Every src or href of the page, <link> tags, and the size of each <script>'s text."""

    def __init__(self):
        super().__init__()
        self.urls, self.links, self.scripts, self._in_script = [], [], [], False

    def handle_starttag(self, tag, attrs):
        for key, value in attrs:
            if key in ("src", "href", "srcset", "data", "poster", "action") and value is not None:
                self.urls.append((tag, key, value))
        if tag == "link":
            self.links.append(attrs)
        if tag == "script":
            self._in_script = True
            self.scripts.append(0)

    def handle_endtag(self, tag):
        if tag == "script":
            self._in_script = False

    def handle_data(self, data):
        if self._in_script:
            self.scripts[-1] += len(data)


class Report(unittest.TestCase):
    @classmethod
    def setUpClass(cls):
        cls.dir = {k: os.path.join(WORK, k) for k in ("evolve", "refine", "compare", "land", "program")}
        swarmtune("evolve", PROTOCOL, "--trials", "1", "--population", "6", "--generations", "3",
                  "--held-out-trials", "2", "--reevaluate-top", "3", "--hall-of-fame", "3", "--quiet",
                  "--out", cls.dir["evolve"])
        with open(os.path.join(cls.dir["evolve"], "best.json")) as f:
            cls.best = json.load(f)
        swarmtune("simulate", "--theta", repr(cls.best["theta"]), "--rho", repr(cls.best["rho"]),
                  "--duration", "60", "--html", os.path.join(cls.dir["evolve"], "replay.html"))
        swarmtune("refine", PROTOCOL, "--algorithm", "LN_SBPLX", "--budget", "16", "--trials", "1",
                  "--held-out-trials", "1", "--theta", "0.5", "--rho", "100", "--out", cls.dir["refine"])
        swarmtune("compare", PROTOCOL, "--optimisers", "ga,LN_SBPLX", "--budget", "16", "--repeats", "2",
                  "--trials", "1", "--held-out-trials", "1", "--checkpoints", "2", "--ga-population", "4",
                  "--out", cls.dir["compare"])
        cls.land_csv = os.path.join(cls.dir["land"], "landscape.csv")
        swarmtune("landscape", PROTOCOL, "--theta", "0:1:3", "--log-rho", "0:9:4", "--trials", "1",
                  "--out", cls.land_csv)
        # evolve --objective-command: a program (experiments/objective/example.py) as the objective.
        objective = os.path.join(SOURCE, "experiments", "objective")
        swarmtune("evolve", "--objective-command", os.path.join(objective, "example.py"), "--space",
                  os.path.join(objective, "space.toml"), "--population", "6", "--generations", "2",
                  "--held-out-trials", "2", "--reevaluate-top", "3", "--hall-of-fame", "3", "--quiet",
                  "--out", cls.dir["program"])
        with open(os.path.join(cls.dir["program"], "best.json")) as f:
            cls.program_best = json.load(f)
        cls.pages, cls.doms = {}, {}
        runs = {"evolve": [cls.dir["evolve"], "--landscape", cls.land_csv], "refine": [cls.dir["refine"]],
                "compare": [cls.dir["compare"]], "land": [cls.land_csv], "program": [cls.dir["program"]]}
        for kind, argv in runs.items():
            done = report(*argv)
            if done.returncode != 0:
                raise AssertionError(f"report.py {' '.join(argv)} exited {done.returncode}: {done.stderr}")
            page = done.stdout.strip()
            with open(page) as f:
                cls.pages[kind] = f.read()
            cls.doms[kind] = dump_dom(page)

    def charts(self, kind):
        return re.search(r"<body[^>]* data-charts=[\"']([^\"']*)[\"']", self.pages[kind]).group(1).split()

    def test_pages_are_written_where_promised(self):
        for kind in ("evolve", "refine", "compare", "land"):
            self.assertTrue(os.path.isfile(os.path.join(self.dir[kind], "report.html")), kind)
            self.assertEqual([n for n in os.listdir(self.dir[kind]) if n.startswith(".report-")], [], kind)

    def test_no_external_resources_and_plotly_embedded_once(self):
        for kind, text in self.pages.items():
            parser = Resources()
            parser.feed(text)
            remote = [u for u in parser.urls if re.match(r"^\s*([a-z][a-z0-9+.-]*:|//)", u[2], re.I)]
            self.assertEqual(remote, [], kind)  # every src/href is relative (the replay link)
            self.assertEqual(parser.links, [], kind)
            self.assertFalse(re.search(r"<script[^>]*\ssrc=", text), kind)
            self.assertNotIn("@import", text.split("<script", 1)[0], kind)
            self.assertEqual(sum(1 for n in parser.scripts if n > 1_000_000), 1, f"{kind}: one plotly.js")

    def test_every_chart_is_drawn_by_plotly(self):
        expected = {"evolve": {"fitness", "population", "genes", "held-out"},
                    "refine": {"refine-curve", "refine-points"},
                    "compare": {"compare-curve", "compare-answers"}, "land": {"landscape"},
                    "program": {"fitness", "population", "genes", "held-out"}}
        for kind, dom in self.doms.items():
            names = self.charts(kind)
            self.assertEqual(set(names), expected[kind], kind)
            self.assertEqual(dom.count('class="plot-container'), len(names), kind)
            for name in names:
                part = chart_dom(dom, name)
                for what, pattern in (("plotly's plot", r'class="chart js-plotly-plot"'),
                                      ("an SVG", r'<svg class="main-svg"'), ("a trace", r'class="trace '),
                                      ("x-axis title", r'class="x\d*title"'), ("y-axis title", r'class="y\d*title"')):
                    self.assertTrue(re.search(pattern, part), f"{kind}/{name}: no {what} in the DOM")

    def test_evolve_answer_equals_best_json(self):
        text = self.doms["evolve"]
        for key in ("theta", "rho", "fitness"):
            self.assertEqual(float(element(text, f"answer-{key}")[0]), self.best[key], key)
        table = re.search(r"<table id=\"hall-of-fame\">(.*?)</table>", text, re.S).group(1)
        self.assertEqual(table.count("<tr>") - 1, len(self.best["hall_of_fame"]))

    def test_evolve_fitness_chart_equals_generations_csv(self):
        rows = read_csv(os.path.join(self.dir["evolve"], "generations.csv"))
        data = data_block(self.doms["evolve"], "fitness")
        self.assertEqual(data["generation"], [int(r["generation"]) for r in rows])
        self.assertEqual(data["best"], [float(r["best_fitness"]) for r in rows])
        self.assertEqual(data["mean"], [float(r["mean_fitness"]) for r in rows])
        self.assertEqual(data["answer"]["ci"], self.best["ci"])

    def test_evolve_population_is_every_training_evaluation(self):
        with open(os.path.join(self.dir["evolve"], "evaluations.jsonl")) as f:
            lines = [json.loads(line) for line in f if line.strip()]
        train = [e for e in lines if e["phase"] == "train"]
        held = [e for e in lines if e["phase"] == "held_out"]
        data = data_block(self.doms["evolve"], "population")
        self.assertEqual(data["mode"], "points")
        self.assertEqual(data["theta"], [e["theta"] for e in train])
        self.assertEqual(data["generation"], [e["generation"] for e in train])
        self.assertEqual(data["landscape"], self.land_csv)
        # plotly drew one marker per evaluation in the population trace (one more for each mark)
        part = chart_dom(self.doms["evolve"], "population")
        self.assertEqual(len(re.findall(r'class="point[" ]', part)), len(train) + 2)
        self.assertIn('class="hm"', part)  # the landscape behind it
        out = data_block(self.doms["evolve"], "held-out")
        self.assertEqual(sorted(out["held_out_fitness"]), sorted(e["fitness"] for e in held))

    def test_evolve_links_its_replay(self):
        self.assertRegex(self.doms["evolve"], r"<a id=\"replay-link\" href=\"replay\.html\">")

    def test_a_programs_evolve_page_speaks_of_its_program_not_the_simulator(self):
        text = self.doms["program"]
        for key in ("theta", "rho", "gain"):  # its space's own parameters, by their names
            self.assertEqual(float(element(text, f"answer-parameter-{key}")[0]), self.program_best[key], key)
        self.assertEqual(float(element(text, "answer-fitness")[0]), self.program_best["fitness"])
        self.assertIn("example.py</code> (--objective-command)", text)
        self.assertIn("fitness (the program's last line)", text)  # the fitness axis
        self.assertNotIn("n·(1−s/T)·(d/T)·c", text)
        self.assertNotIn("The answer's replay", text)  # a replay is the simulator's
        self.assertNotIn("the paper's θ = 1, ρ = 600", text)
        table = re.search(r"<table id=\"hall-of-fame\">(.*?)</table>", text, re.S).group(1)
        header = re.search(r"<tr>(.*?)</tr>", table, re.S).group(1)
        self.assertIn("<th>gain</th>", header)  # the program's further parameter
        self.assertIn("<th>runs</th>", header)
        self.assertNotIn("<th>n</th>", header)
        self.assertEqual(table.count("<tr>") - 1, len(self.program_best["hall_of_fame"]))

    def test_refine_curve_equals_evaluations_csv(self):
        rows = read_csv(os.path.join(self.dir["refine"], "evaluations.csv"))
        data = data_block(self.doms["refine"], "refine-curve")
        self.assertEqual(data["fitness"], [float(r["fitness"]) for r in rows])
        self.assertEqual(data["cumulative_simulations"], [int(r["cumulative"]) for r in rows])
        with open(os.path.join(self.dir["refine"], "best.json")) as f:
            best = json.load(f)
        self.assertEqual(float(element(self.doms["refine"], "answer-theta")[0]), best["theta"])
        self.assertEqual(float(element(self.doms["refine"], "answer-fitness")[0]), best["fitness"])

    def test_compare_curves_and_tables_equal_the_csvs(self):
        rows = read_csv(os.path.join(self.dir["compare"], "curve.csv"))
        data = data_block(self.doms["compare"], "compare-curve")["optimisers"]
        self.assertEqual(list(data), ["ga", "LN_SBPLX"])
        for name, curve in data.items():
            mine = [r for r in rows if r["optimiser"] == name]
            self.assertEqual(curve["simulations"], [int(r["simulations"]) for r in mine], name)
            self.assertEqual(curve["median"], [float(r["median"]) for r in mine], name)
            self.assertEqual(curve["q1"], [float(r["q1"]) for r in mine], name)
            self.assertEqual(curve["q3"], [float(r["q3"]) for r in mine], name)
        for table, name in (("results-table", "table.csv"), ("tests-table", "tests.csv")):
            body = re.search(r"<table id=\"" + table + r"\">(.*?)</table>", self.doms["compare"], re.S).group(1)
            self.assertEqual(body.count("<tr>") - 1, len(read_csv(os.path.join(self.dir["compare"], name))))

    def test_landscape_maximum_equals_the_csv(self):
        rows = read_csv(self.land_csv)
        top = max(rows, key=lambda r: float(r["fitness"]))
        data = data_block(self.doms["land"], "landscape")
        self.assertEqual(data["max"]["fitness"], float(top["fitness"]))
        self.assertEqual((data["max"]["x"], data["max"]["y"]), (float(top["theta"]), float(top["log10_rho"])))
        self.assertEqual(max(v for row in data["z"] for v in row if v is not None), float(top["fitness"]))
        self.assertEqual(float(element(self.doms["land"], "answer-fitness")[0]), float(top["fitness"]))
        self.assertEqual(float(element(self.doms["land"], "answer-theta")[0]), float(top["theta"]))
        self.assertIn('class="hm"', chart_dom(self.doms["land"], "landscape"))

    def test_a_big_run_is_subsampled_and_a_long_one_drawn_as_a_density(self):
        """A made-up evolve folder (the small run's config.toml and columns): 25 000 evaluations in
        50 generations are drawn as 20 000 points; 150 generations as a density."""
        for generations, per in ((50, 500), (150, 10)):
            folder = os.path.join(WORK, f"big{generations}")
            os.makedirs(folder)
            shutil.copy(os.path.join(self.dir["evolve"], "config.toml"), folder)
            with open(os.path.join(self.dir["evolve"], "generations.csv")) as f:
                header = f.readline()
            whole = ("generation", "distinct", "invalid", "simulations")
            with open(os.path.join(folder, "generations.csv"), "w") as f:
                f.write(header)
                for g in range(generations):
                    f.write(",".join(str(g) if c in whole else "0.5" for c in header.strip().split(",")) + "\n")
            with gzip.open(os.path.join(folder, "evaluations.jsonl.gz"), "wt") as f:  # the .gz alone
                for k in range(generations * per):
                    f.write(json.dumps({"phase": "train", "generation": k // per, "index": k % per,
                                        "theta": (k % 97) / 96, "rho": 10 ** ((k % 89) / 10), "fitness": 0.1}) + "\n")
            done = report(folder)
            self.assertEqual(done.returncode, 0, done.stderr)
            with open(os.path.join(folder, "report.html")) as f:
                text = f.read()
            data = data_block(text, "population")
            self.assertEqual(data["evaluations"], generations * per)
            self.assertTrue(re.search(r"id=[\"']no-answer[\"']", text), "no best.json: a run in progress")
            if generations <= 100:
                self.assertEqual((data["mode"], data["drawn"], len(data["theta"])), ("points", 20000, 20000))
                self.assertTrue("Drawn: 20000 of the 25000 evaluations" in text, "the page says it subsampled")
            else:
                self.assertEqual(data["mode"], "density")
                self.assertEqual(sum(c or 0 for row in data["counts"] for c in row), generations * per)

    def refused(self, argv, names, out):
        done = report(*argv)
        self.assertEqual(done.returncode, 2, done.stdout + done.stderr)
        lines = done.stderr.strip().splitlines()
        self.assertEqual(len(lines), 1, done.stderr)
        self.assertIn(names, lines[0])
        self.assertFalse(os.path.exists(out), out)
        return lines[0]

    def test_the_report_command_runs_the_script_and_passes_on_its_refusal(self):
        page = os.path.join(WORK, "via-command.html")
        done = subprocess.run([BINARY, "report", self.dir["compare"], "--out", page], capture_output=True,
                              text=True, timeout=120)
        self.assertEqual(done.returncode, 0, done.stderr)
        with open(page) as f:
            self.assertIn('id="answer-fitness"', f.read())
        empty = os.path.join(WORK, "empty-for-command")
        os.makedirs(empty)
        done = subprocess.run([BINARY, "report", empty], capture_output=True, text=True, timeout=120)
        self.assertEqual(done.returncode, 2, done.stderr)
        self.assertEqual(len(done.stderr.strip().splitlines()), 1, done.stderr)
        self.assertIn(empty, done.stderr)
        # The script's refusal in the binary's own form, as every other command's.
        self.assertTrue(done.stderr.startswith("swarmtune: error: report: " + empty), done.stderr)
        done = subprocess.run([BINARY, "report", os.path.join(WORK, "no-such-run")], capture_output=True, text=True)
        self.assertEqual(done.returncode, 2)
        self.assertIn("no-such-run: no such folder or file", done.stderr)

    def test_an_empty_folder_is_refused_naming_it(self):
        empty = os.path.join(WORK, "empty")
        os.makedirs(empty)
        line = self.refused([empty], empty, os.path.join(empty, "report.html"))
        self.assertIn("not a swarmtune run folder", line)

    def test_damaged_files_are_refused_naming_them(self):
        bad = os.path.join(WORK, "bad-json")
        shutil.copytree(self.dir["evolve"], bad, ignore=shutil.ignore_patterns("report.html"))
        with open(os.path.join(bad, "best.json"), "w") as f:
            f.write('{"theta": 0.5, ')
        self.refused([bad], os.path.join(bad, "best.json") + ": not valid JSON", os.path.join(bad, "report.html"))
        # Numbers no run writes are a damaged file, not an answer to draw: θ = 1e308, ρ = −5, NaN.
        with open(os.path.join(self.dir["evolve"], "best.json")) as f:
            good = json.load(f)
        for key, value, allowed in (("theta", 1e308, "[0, 1]"), ("rho", -5, "(0, 1e+300]"),
                                    ("fitness", float("nan"), "NaN: not a finite number")):
            damaged = dict(good, **{key: value})
            with open(os.path.join(bad, "best.json"), "w") as f:
                json.dump(damaged, f)
            line = self.refused([bad], os.path.join(bad, "best.json") + f": '{key}' is ", allowed)
            self.assertIn("which no run writes", line)
        cut = os.path.join(WORK, "bad-csv")
        os.makedirs(cut)
        with open(os.path.join(cut, "landscape.csv"), "w") as f:
            f.write("i,j,theta,fitness\n0,0,0,0.5\n")
        self.refused([cut], os.path.join(cut, "landscape.csv") + ": no column 'log10_rho'",
                     os.path.join(cut, "report.html"))


def main():
    global WORK
    for path, why in ((BINARY, "the swarmtune binary"), (CHROMIUM, "chromium (Debian's `chromium`)"),
                      (PYTHON, "the Python that runs report.py")):
        if not os.access(path, os.X_OK):
            print(f"report_test: SKIPPED: no {why} at {path}")
            return SKIP
    if subprocess.run([PYTHON, "-c", "import numpy, plotly"], capture_output=True).returncode != 0:
        print(f"report_test: SKIPPED: {PYTHON} has no numpy or plotly (Debian's python3-plotly)")
        return SKIP
    WORK = tempfile.mkdtemp(prefix="report_test-")
    try:
        program = unittest.main(argv=[sys.argv[0]], exit=False, verbosity=2)
    finally:
        shutil.rmtree(WORK, ignore_errors=True)
    return 0 if program.result.wasSuccessful() else 1


if __name__ == "__main__":
    sys.exit(main())
