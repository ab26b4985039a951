#!/usr/bin/python3
"""test_docs.py ROOT - the rules of the user's pages, README.md and docs/*.md under ROOT:
 - every relative link and image resolves to a file in the repository, and every #anchor
   to a heading of its page (GitHub's heading ids);
 - no link leaves the repository (no http(s) links, no ../ above ROOT);
 - no path outside the repository is named, but the test data's ../shared/data;
 - no page mentions issues or issue numbers (the pages describe the code as it is);
 - README.md stays the short front door (at most 16 KiB) and docs/README.md links every
   page of docs/.
It first runs the rules on pages known to be bad (and one known to be good), so that a
checker that has stopped catching anything fails too."""
import os
import re
import sys
import tempfile

README_LIMIT = 16 * 1024
DATA = "../shared/data"

FENCE = re.compile(r"^(```|~~~).*?^\1[ \t]*$", re.M | re.S)
COMMENT = re.compile(r"<!--.*?-->", re.S)
LINK = re.compile(r"!?\[(?:[^\[\]]|\[[^\[\]]*\])*\]\(\s*<?([^)\s>]*)>?(?:\s+\"[^\"]*\")?\s*\)")
REF_LINK = re.compile(r"^\s*\[[^\]]+\]:\s*<?(\S+?)>?(?:\s|$)", re.M)
HEADING = re.compile(r"^#{1,6}[ \t]+(.+?)[ \t#]*$", re.M)
ISSUE = re.compile(r"\bissues?\b|(?<![\w&/#])#\d+\b", re.I)
ABSOLUTE = re.compile(r"(?<![\w.~$-])/(?:work|home|root|tmp|mnt|srv|opt|scratch)/")
UPWARD = re.compile(r"(?:\.\./)+[^\s`'\")\]>,;]*")


def blank(match):
    """Keeps line numbers: a removed block leaves its newlines."""
    return "\n" * match.group(0).count("\n")


def prose(text):
    return COMMENT.sub(blank, FENCE.sub(blank, text))


def slug(heading):
    """GitHub's heading id: lower case, markup and punctuation dropped, spaces to -."""
    h = re.sub(r"\[([^\]]*)\]\([^)]*\)", r"\1", heading)  # a link keeps its text
    h = re.sub(r"[`*]", "", h).strip().lower()
    h = re.sub(r"[^\w\- ]", "", h)
    return h.replace(" ", "-")


def anchors(text):
    seen, found = {}, set()
    for m in HEADING.finditer(prose(text)):
        s = slug(m.group(1))
        n = seen.get(s, 0)
        seen[s] = n + 1
        found.add(s if n == 0 else "%s-%d" % (s, n))
    return found


def line_of(text, pos):
    return text.count("\n", 0, pos) + 1


def inside(root, path):
    root = os.path.realpath(root)
    path = os.path.realpath(path)
    return path == root or path.startswith(root + os.sep)


def check_page(root, path):
    """The problems of one page, as 'FILE:LINE: what' strings."""
    rel = os.path.relpath(path, root)
    here = os.path.dirname(path)
    text = open(path, encoding="utf-8").read()
    problems = []

    def say(pos, what):
        problems.append("%s:%d: %s" % (rel, line_of(text, pos), what))

    for m in ISSUE.finditer(text):
        say(m.start(), "mentions %r: describe the code, not the tracker" % m.group(0))
    for m in ABSOLUTE.finditer(text):
        say(m.start(), "names a path outside the repository (%s...)" % m.group(0))
    if os.path.realpath(root) in text:
        say(text.index(os.path.realpath(root)), "names the checkout's absolute path")
    for m in UPWARD.finditer(text):
        token = m.group(0)
        if token == DATA or token.startswith(DATA + "/"):
            continue
        if not inside(root, os.path.join(here, token.split("#")[0])):
            say(m.start(), "names %s, outside the repository (only %s is allowed)"
                % (token, DATA))

    body = prose(text)
    targets = [(m.start(1), m.group(1)) for m in LINK.finditer(body)]
    targets += [(m.start(1), m.group(1)) for m in REF_LINK.finditer(body)]
    for pos, target in targets:
        if not target:
            say(pos, "empty link")
            continue
        if re.match(r"[a-z][a-z0-9+.-]*:", target, re.I):
            say(pos, "links outside the repository (%s)" % target)
            continue
        file_part, _, frag = target.partition("#")
        dest = os.path.normpath(os.path.join(here, file_part)) if file_part else path
        if not inside(root, dest):
            say(pos, "links outside the repository (%s)" % target)
        elif not os.path.exists(dest):
            say(pos, "broken link: %s does not exist" % target)
        elif frag:
            if not dest.endswith(".md") or os.path.isdir(dest):
                say(pos, "anchor #%s into %s, which is not a page" % (frag, file_part))
            elif frag not in anchors(open(dest, encoding="utf-8").read()):
                say(pos, "broken anchor: %s has no heading #%s" % (file_part or rel, frag))
    return problems


def check_tree(root):
    problems = []
    readme = os.path.join(root, "README.md")
    docs = os.path.join(root, "docs")
    pages = [readme] + sorted(os.path.join(docs, f) for f in os.listdir(docs)
                              if f.endswith(".md")) if os.path.isdir(docs) else [readme]
    for page in pages:
        problems += check_page(root, page)
    size = os.path.getsize(readme)
    if size > README_LIMIT:
        problems.append("README.md: %d bytes, over %d: move reference material to docs/"
                        % (size, README_LIMIT))
    index = os.path.join(docs, "README.md")
    if not os.path.exists(index):
        problems.append("docs/README.md (the index of docs/) is missing")
    else:
        linked = {os.path.realpath(os.path.join(docs, m.group(1).partition("#")[0]))
                  for m in LINK.finditer(prose(open(index, encoding="utf-8").read()))}
        for page in pages[1:]:
            if page != index and os.path.realpath(page) not in linked:
                problems.append("docs/README.md does not link %s"
                                % os.path.relpath(page, root))
    return problems


def self_test():
    """The rules must catch each of these, and pass the good page."""
    bad = {
        "a broken link": "[x](missing.md)\n",
        "a broken anchor": "# Title\n[x](#no-such-heading)\n",
        "an issue number": "Fixed in #13.\n",
        "an issue": "This meets the issue's target.\n",
        "a path above the repository": "See `../shared/DESIGN.md`.\n",
        "a link above the repository": "[design](../DESIGN.md)\n",
        "an absolute path": "Read /work/shared/DESIGN.md first.\n",
        "a web link": "[VTK](https://vtk.org)\n",
    }
    good = ("# A page\n\n## Quick start: C++\n\nData in `../shared/data/combustor`.\n"
            "[up](#quick-start-c) [self](README.md#a-page)\n```sh\n# a comment, not a heading\n```\n")
    failures = []
    with tempfile.TemporaryDirectory() as root:
        os.mkdir(os.path.join(root, "docs"))
        open(os.path.join(root, "docs", "README.md"), "w").write("# Docs\n")
        for what, page in bad.items():
            open(os.path.join(root, "README.md"), "w").write(page)
            if not check_tree(root):
                failures.append("self-test: %s was not caught" % what)
        open(os.path.join(root, "README.md"), "w").write("x" * (README_LIMIT + 1))
        if not check_tree(root):
            failures.append("self-test: an oversized README.md was not caught")
        open(os.path.join(root, "README.md"), "w").write(good)
        open(os.path.join(root, "docs", "extra.md"), "w").write("# Extra\n")
        if not any("does not link docs/extra.md" in p for p in check_tree(root)):
            failures.append("self-test: a page missing from docs/README.md was not caught")
        os.remove(os.path.join(root, "docs", "extra.md"))
        failures += ["self-test: a good page was refused: " + p for p in check_tree(root)]
    return failures


def main():
    root = sys.argv[1] if len(sys.argv) > 1 else "."
    problems = self_test() + check_tree(root)
    for p in problems:
        print("FAIL:", p)
    if problems:
        return 1
    print("ok: README.md (%d bytes) and docs/ keep their rules"
          % os.path.getsize(os.path.join(root, "README.md")))
    return 0


if __name__ == "__main__":
    sys.exit(main())
