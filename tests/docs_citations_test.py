#!/usr/bin/env python3
"""The documents cite what exists: every repository path written in backticks or as a relative
link in README.md, CONTRIBUTING.md, docs/ and results/'s two summary pages names a file or folder
that is there, and every C++ name written as `ns::name` (sim::, fitness::, ga::) is declared in
that namespace's folder. A document that outlives a rename fails here, naming the file, the line
and the citation.

Usage: docs_citations_test.py SOURCE_DIR
"""
import os
import re
import sys

DOCUMENTS = ["README.md", "CONTRIBUTING.md", "results/README.md", "results/PERFORMANCE.md"]
TOP = ("sim/", "fitness/", "ga/", "experiments/", "tests/", "docs/", "results/", "fuzz/", ".ci/")
NAMESPACES = {"sim": "sim", "fitness": "fitness", "ga": "ga"}

# A path in backticks: starts with a top-level folder, no spaces, no glob or placeholder.
PATH = re.compile(r"`((?:%s)[^`\s]*)`" % "|".join(re.escape(t) for t in TOP))
# A relative Markdown link target.
LINK = re.compile(r"\]\((?!https?:|#|mailto:)([^)\s]+)\)")
# A qualified C++ name: ns::Name or ns::Name::member (a call's parentheses dropped).
QUALIFIED = re.compile(r"`(sim|fitness|ga)::([A-Za-z_][A-Za-z0-9_]*)((?:::[A-Za-z_][A-Za-z0-9_]*)*)")


def sources_of(root, folder):
    text = []
    for base, _, files in os.walk(os.path.join(root, folder)):
        for name in files:
            if name.endswith((".h", ".cpp")):
                with open(os.path.join(base, name), encoding="utf-8") as f:
                    text.append(f.read())
    return "\n".join(text)


def path_exists(root, cited):
    cited = cited.rstrip(".,;:")
    cited = re.sub(r":\d+(-\d+)?$", "", cited)  # file.cpp:120
    if any(c in cited for c in "*?{}<>|") or "NAME" in cited or "..." in cited or "…" in cited:
        return True  # a pattern or a placeholder, not one file
    return os.path.exists(os.path.join(root, cited))


def main():
    root = sys.argv[1] if len(sys.argv) > 1 else "."
    documents = list(DOCUMENTS)
    documents += sorted("docs/" + n for n in os.listdir(os.path.join(root, "docs")) if n.endswith(".md"))
    code = {ns: sources_of(root, folder) for ns, folder in NAMESPACES.items()}
    problems = []
    cited_paths = cited_names = 0
    for doc in documents:
        with open(os.path.join(root, doc), encoding="utf-8") as f:
            lines = f.read().split("\n")
        for number, line in enumerate(lines, 1):
            for m in PATH.finditer(line):
                cited_paths += 1
                if not path_exists(root, m.group(1)):
                    problems.append(f"{doc}:{number}: `{m.group(1)}` does not exist")
            for m in LINK.finditer(line):
                target = m.group(1).split("#")[0]
                if not target:
                    continue
                cited_paths += 1
                if not os.path.exists(os.path.normpath(os.path.join(root, os.path.dirname(doc), target))):
                    problems.append(f"{doc}:{number}: link ({m.group(1)}) does not resolve")
            for m in QUALIFIED.finditer(line):
                cited_names += 1
                ns, first, rest = m.group(1), m.group(2), m.group(3)
                last = rest.split("::")[-1] if rest else first
                for word in {first, last}:
                    if not re.search(r"\b%s\b" % re.escape(word), code[ns]):
                        problems.append(f"{doc}:{number}: `{ns}::{first}{rest}`: '{word}' is in no file of {ns}/")
    if problems:
        print("docs_citations_test: documents cite what is not there:")
        for p in problems:
            print("  " + p)
        return 1
    # A check that found nothing to check could not fail: insist the documents cite something.
    if cited_paths < 50 or cited_names < 20:
        print(f"docs_citations_test: only {cited_paths} paths and {cited_names} names found; the patterns broke")
        return 1
    print(f"docs_citations_test: {cited_paths} paths and {cited_names} names in {len(documents)} documents, all there")
    return 0


if __name__ == "__main__":
    sys.exit(main())
