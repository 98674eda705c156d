#!/usr/bin/python3
"""Hostile text in every page and picture swarmtune writes: scenario names made by a
fixed-seed generator from the pieces that break markup (< > & " ', </script>, <!--, ]]>,
javascript:, control characters, non-ASCII UTF-8, placeholders of the page's template, very long
strings) go through `swarmtune simulate --svg --html`, and hostile folder, file, parameter and
optimiser names through `swarmtune report` (a refine folder with its --replay link, a compare
folder, a landscape slice). Then:

  SVG   parsed by xml.etree: well-formed, the same elements with the same attributes as the same
        run under a plain name, and the title's text the name, character for character (what XML
        cannot hold at all, C0 controls, as U+FFFD);
  HTML  loaded in headless Chromium (--dump-dom, after its scripts ran): the same elements with the
        same attribute names as the same page under a plain name (so no <script>, <img onerror>,
        comment-swallowed block or extra attribute), the name as text where the page shows it, and
        every href a relative link (the replay file named "javascript:..." a percent-encoded path).

Usage: page_escaping_test.py SWARMTUNE CHROMIUM WORKDIR (run by /usr/bin/python3, which has
Debian's python3-plotly for report.py). Exits 77 (skipped, saying why) only without CHROMIUM.
"""
import csv
import html
import json
import os
import random
import re
import shutil
import subprocess
import sys
import urllib.parse
import xml.etree.ElementTree as ET
from html.parser import HTMLParser

SKIP = 77
SEED = 40  # the number: the same names on every run
# What a script smuggled in would do: mark the page that frames the pages under test (doms()).
PWN = "top.document.body.dataset.pwned=1"
PIECES = ["<", ">", "&", '"', "'", "</script>", f"<script>{PWN}</script>", "<!--", "-->",
          "<!--<script>", "]]>", "<![CDATA[", f"javascript:{PWN}", "</title>", f"<img src=x onerror={PWN}>",
          '<b id="pwn">', f"<a href=\"javascript:{PWN}\">x</a>", "&amp;", "&#x3c;", "&lt;", "@TITLE@", "@ARENA@",
          "@FRAMES@", "\x01", "\x08", "\x0b", "\x0c", "\x1b", "\x1f", "\x7f", "\x85", "\t", "\u2028", "é",
          "Ω", "中文", "😀", "\ufeff", "R&D <v2>", f"<svg onload={PWN}>", "{}", "%s", "\\", " ", "fig4a"]
PLAIN = "plain"


def fail(message):
    print(f"page_escaping_test: FAIL: {message}")
    sys.exit(1)


def hostile_names(count):
    rng = random.Random(SEED)
    names = [f"</title><script>{PWN}</script>", "R&D <v2>", "<!--<script>", f"javascript:{PWN}"]
    while len(names) < count - 1:
        names.append("".join(rng.choice(PIECES) for _ in range(rng.randint(1, 12))))
    names.append("".join(rng.choice(PIECES) for _ in range(3000)))  # very long: tens of kB
    return names


def shown(name):
    """The name as the page shows it: C0 controls other than tab, LF, CR as U+FFFD (XML 1.0 cannot
    hold them, not even as references)."""
    return "".join("\ufffd" if ord(c) < 0x20 and c not in "\t\n\r" else c for c in name)


def toml_string(text):
    return '"' + "".join(c if c.isprintable() and c not in '"\\' or c == " " else f"\\u{ord(c):04x}"
                         if ord(c) < 0x10000 else f"\\U{ord(c):08x}" for c in text) + '"'


def run(argv, check=True):
    try:
        done = subprocess.run(argv, capture_output=True, timeout=240)
    except subprocess.TimeoutExpired:
        fail(f"{argv[:3]} did not end in 240 s")
    if check and done.returncode != 0:
        fail(f"{argv[:3]} exited {done.returncode}: {done.stderr.decode(errors='replace')[-600:]}")
    return done


class Skeleton(HTMLParser):
    """An HTML document as its elements (tag, attribute names) in order, and the text of the elements
    kept by id or tag."""

    def __init__(self):
        super().__init__(convert_charrefs=True)
        self.elements, self.texts, self.attrs, self.open = [], {}, [], []

    def handle_starttag(self, tag, attrs):
        self.elements.append((tag, tuple(sorted(k for k, _ in attrs))))
        self.attrs.append((tag, dict(attrs)))
        key = dict(attrs).get("id") or tag
        if tag not in ("area", "base", "br", "col", "embed", "hr", "img", "input", "link", "meta", "source",
                       "track", "wbr"):
            self.open.append(key)
            self.texts.setdefault(key, "")

    def handle_endtag(self, tag):
        if self.open:
            self.open.pop()

    def handle_data(self, data):
        for key in self.open:
            self.texts[key] += data


def doms(chromium, pages, work):
    """Each page's DOM in Chromium once its scripts have run, as a Skeleton, from one Chromium: a
    frame page loads them one by one in an iframe and writes each one's documentElement.outerHTML
    (what --dump-dom writes) as the text of a <pre>; a Chromium start per page would take seconds."""
    urls = ["file://" + urllib.parse.quote(os.path.abspath(p)) for p in pages]
    frame = os.path.join(work, "frames.html")
    with open(frame, "w", encoding="utf-8") as f:
        f.write("<!DOCTYPE html><html><body><script>\nconst PAGES = " + json.dumps(urls).replace("<", "\\u003c")
                + """;
let k = 0;
function next() {
  if (k === PAGES.length) { document.body.setAttribute('data-done', String(k)); return; }
  const f = document.createElement('iframe');
  f.style.width = '1200px'; f.style.height = '2000px';
  f.onload = () => setTimeout(() => {
    const pre = document.createElement('pre'); pre.id = 'dom-' + k;
    pre.textContent = f.contentDocument.documentElement.outerHTML;
    document.body.appendChild(pre); f.remove(); k++; next(); }, 50);
  f.src = PAGES[k]; document.body.appendChild(f);
}
next();
</script></body></html>
""")
    profile = os.path.join(work, "profile")
    # --no-sandbox: CI runs as root; --allow-file-access-from-files: the frame page may read its
    # iframes' documents (all file: URLs).
    out = run([chromium, "--headless", "--no-sandbox", "--disable-gpu", "--disable-dev-shm-usage",
               "--allow-file-access-from-files", "--virtual-time-budget=60000", f"--user-data-dir={profile}",
               "--window-size=1280,2000", "--dump-dom", "file://" + urllib.parse.quote(frame)]).stdout.decode()
    if "data-pwned" in out:
        fail("a hostile name ran as script in one of the pages: " + ", ".join(pages))
    if f'data-done="{len(pages)}"' not in out:
        fail(f"chromium did not load all {len(pages)} pages: {out[-300:]!r}")
    found = dict(re.findall(r'<pre id="dom-(\d+)">(.*?)</pre>', out, re.S))
    result = []
    for k, page in enumerate(pages):
        if str(k) not in found:
            fail(f"no DOM from chromium for {page}")
        skeleton = Skeleton()
        skeleton.feed(html.unescape(found[str(k)]))
        result.append(skeleton)
    return result


def same_elements(got, want, what):
    if got.elements != want.elements:
        extra = [e for e in got.elements if e not in want.elements][:5]
        fail(f"{what}: {len(got.elements)} elements, the plain page has {len(want.elements)}; "
             f"not in the plain page: {extra}")


def svg_skeleton(path):
    try:
        root = ET.parse(path).getroot()
    except ET.ParseError as e:
        fail(f"{path}: not well-formed XML ({e})")
    return root, [(e.tag, tuple(sorted(e.attrib))) for e in root.iter()]


def check_simulate(swarmtune, work, names, jobs):
    """simulate --svg --html for each name: each SVG by an XML parser here, a few of the pages in
    Chromium later (jobs: page, the plain name's page, what it is, a check of its DOM)."""
    def simulate(k, name):
        scenario = os.path.join(work, f"s{k}.toml")
        with open(scenario, "w", encoding="utf-8") as f:
            f.write(f"name = {toml_string(name)}\n")
        svg, page = os.path.join(work, f"s{k}.svg"), os.path.join(work, f"s{k}.html")
        run([swarmtune, "simulate", scenario, "--robots", "4", "--duration", "20", "--pose-period", "5",
             "--seed", "3", "--svg", svg, "--html", page])
        return svg, page

    plain_svg, plain_page = simulate("plain", PLAIN)
    plain_root, plain_elements = svg_skeleton(plain_svg)
    suffix = plain_root.find("{http://www.w3.org/2000/svg}text").text[len(PLAIN):]  # " · θ = ... · seed 3"
    pages = []
    for k, name in enumerate(names):
        svg, page = simulate(k, name)
        root, elements = svg_skeleton(svg)
        if elements != plain_elements:
            extra = [e for e in elements if e not in plain_elements][:5]
            fail(f"name {name[:80]!r}: the SVG's elements differ from the plain name's; new: {extra}")
        title = root.find("{http://www.w3.org/2000/svg}text").text or ""
        want = shown(name).replace("\r\n", "\n").replace("\r", "\n") + suffix
        if title != want:
            fail(f"name {name[:80]!r}: the SVG's title reads {title[:120]!r}, want {want[:120]!r}")
        pages.append((name, page))

    def title_check(name):
        def check(got):
            for key in ("title", "h3"):
                if got.texts.get(key) != f"swarmtune replay: {shown(name)}{suffix}":
                    fail(f"simulate --html, name {name[:80]!r}: <{key}> reads {got.texts.get(key, '')[:120]!r}")
        return check

    for name, page in pages[:2] + pages[-1:]:  # the issue's own names and the longest
        jobs.append((page, plain_page, f"simulate --html, name {name[:80]!r}", title_check(name)))
    return len(pages)


def write_csv(path, header, rows):
    with open(path, "w", newline="", encoding="utf-8") as f:
        w = csv.writer(f)
        w.writerow(header)
        w.writerows(rows)


def refine_folder(root, name, text, replay_name):
    folder = os.path.join(root, name)
    os.makedirs(folder)
    with open(os.path.join(folder, "best.json"), "w", encoding="utf-8") as f:
        json.dump({"theta": 0.5, "rho": 100.0, "fitness": 0.25, "algorithm": text, "budget": text,
                   "seed": 1}, f)
    write_csv(os.path.join(folder, "evaluations.csv"),
              ["index", "theta", "log10_rho", "fitness", "valid", "cumulative", "phase"],
              [[k, 0.1 * k, 1 + 0.2 * k, 0.05 * k, 1, k + 1, "train"] for k in range(6)])
    replay = os.path.join(folder, text_file(replay_name))
    with open(replay, "w") as f:
        f.write("<!DOCTYPE html><html><body>replay</body></html>\n")
    return folder, replay


def text_file(text):
    """A file name holding the text (no '/', no NUL, at most 200 bytes)."""
    cut = text.replace("/", "_").replace("\0", "_").encode()[:200].decode(errors="ignore")
    return cut or "_"


def compare_folder(root, name, optimisers, text):
    folder = os.path.join(root, name)
    os.makedirs(folder)
    with open(os.path.join(folder, "compare.json"), "w", encoding="utf-8") as f:
        json.dump({"budget": text, "repeats": 2, "seed": text}, f)
    write_csv(os.path.join(folder, "curve.csv"), ["optimiser", "simulations", "median", "q1", "q3"],
              [[o, s, 0.1 * k + 0.001 * s, 0.1 * k, 0.1 * k + 0.002 * s] for k, o in enumerate(optimisers)
               for s in (10, 20, 30)])
    write_csv(os.path.join(folder, "runs.csv"), ["optimiser", "checkpoint", "theta", "log10_rho", "held_out_fitness"],
              [[o, 30, 0.2 * k, 1 + 0.3 * k, 0.1 * k] for k, o in enumerate(optimisers)])
    return folder


def landscape_csv(root, name, x_name, y_name):
    path = os.path.join(root, name + ".csv")
    write_csv(path, ["i", "j", x_name, y_name, "fitness", "valid"],
              [[i, j, 0.5 * i, 2.0 * j, 0.1 * i + 0.05 * j, 1] for i in range(3) for j in range(3)])
    with open(path + ".meta.json", "w", encoding="utf-8") as f:
        json.dump({"slice": f"{x_name}=0:1:3,{y_name}=0:4:3", "seed": 1, "engine": "robots"}, f)
    return path


def check_report(swarmtune, work, names, jobs):
    """swarmtune report on folders and files named by the hostile generator (jobs as above)."""
    hostile = [n for n in names if 0 < len(n.encode()) <= 200]
    # plotly.js reads a few tags of its own in chart labels (<b>, <i>, <br>, <a href>): some of each.
    folder_name, text = hostile[0], hostile[4] + "<!--<script>"
    opt_a = f'<b>{hostile[5]}</b><br><a href="javascript:{PWN}">x</a>'
    opt_b = f"{hostile[6]}<i>é</i>"
    param = "<i>" + re.sub(r"[,=/\0]", "_", hostile[1]) + "</i>"  # a slice's names cannot hold , or =

    def report(source, out, *extra):
        run([swarmtune, "report", source, "--out", out, *extra])
        return out

    # refine: a hostile folder name, best.json strings and a replay file named "javascript:..."
    def refine_page(tag, folder_name, text, replay_name):
        root = os.path.join(work, f"r-{tag}")
        os.makedirs(root)
        folder, replay = refine_folder(root, text_file(folder_name), text, replay_name)
        # The page beside the replay, so that the link is the file's bare name.
        return folder, replay, report(folder, os.path.join(folder, "report.html"), "--replay", replay)

    _, _, plain = refine_page("plain", PLAIN, PLAIN, PLAIN)
    for k, replay_name in enumerate([f"javascript:{PWN};" + text]):
        folder, replay, page = refine_page(k, folder_name, text, replay_name)

        def check(got, folder=folder, replay=replay):
            title = f"refine run {text_file(folder_name)}"
            if got.texts.get("title") != title or got.texts.get("h1") != title:
                fail(f"report (refine): title {got.texts.get('title', '')[:100]!r}, want {title[:100]!r}")
            for _, a in got.attrs:
                url = a.get("href") or a.get("src")
                if url is not None and urllib.parse.urlsplit(url).scheme:
                    fail(f"report (refine): a link {url[:100]!r} with a scheme; the replay is {replay!r}")
            link = [a["href"] for _, a in got.attrs if a.get("id") == "replay-link"]
            want = urllib.parse.urljoin("file://" + os.path.join(folder, "report.html"), link[0] if link else "")
            if urllib.parse.unquote(want) != "file://" + replay:
                fail(f"report (refine): the replay link {link!r} resolves to {want!r}, not {replay!r}")

        jobs.append((page, plain, f"report (refine), folder {folder_name[:60]!r}, replay {replay_name[:60]!r}",
                     check))

    # compare: hostile optimiser names (plotly's legends) and compare.json strings
    def compare_page(tag, optimisers, text):
        return report(compare_folder(work, f"c-{tag}", optimisers, text), os.path.join(work, f"c-{tag}.html"))

    def leader(got):
        if got.texts.get("answer-optimiser") != opt_b:
            fail(f"report (compare): the leader reads {got.texts.get('answer-optimiser')!r}, want {opt_b!r}")

    jobs.append((compare_page("hostile", [opt_a, opt_b], text), compare_page("plain", ["aaa", "bbb"], PLAIN),
                 f"report (compare), optimisers {opt_a[:40]!r}, {opt_b[:40]!r}", leader))

    # landscape: a hostile CSV name and parameter names (plotly's axis titles)
    plain = report(landscape_csv(work, "l-plain", "xx", "yy"), os.path.join(work, "l-plain.html"))
    page = report(landscape_csv(work, text_file(text)[:150], param, param + "2"), os.path.join(work, "l-hostile.html"))
    jobs.append((page, plain, f"report (landscape), parameter {param[:60]!r}", lambda got: None))
    return 3


def main():
    if len(sys.argv) != 4:
        fail("usage: page_escaping_test.py SWARMTUNE CHROMIUM WORKDIR")
    swarmtune, chromium, work = sys.argv[1], sys.argv[2], os.path.abspath(sys.argv[3])
    if not chromium or not shutil.which(chromium):
        print("page_escaping_test: SKIPPED: no chromium found (experiments/install-deps.sh installs Debian's "
              "`chromium`; re-run cmake after installing it)")
        sys.exit(SKIP)
    shutil.rmtree(work, ignore_errors=True)
    os.makedirs(work)
    names = hostile_names(24)
    jobs = []
    svgs = check_simulate(swarmtune, work, names, jobs)
    simulate_pages = len(jobs)
    reports = check_report(swarmtune, work, names, jobs)
    pages = list(dict.fromkeys(p for job in jobs for p in job[:2]))
    got = dict(zip(pages, doms(chromium, pages, work)))
    for page, plain, what, check in jobs:
        same_elements(got[page], got[plain], what)
        check(got[page])
    print(f"page_escaping_test: {svgs} hostile scenario names through simulate's SVG (xml.etree), {simulate_pages} "
          f"of its HTML pages and {reports} report pages with hostile names in Chromium: all as text")

if __name__ == "__main__":
    main()
