#!/usr/bin/env python3
"""Fails on a dead relative link in README.md and docs/**/*.md.

usage: check_links.py ROOT            check ROOT/README.md and every ROOT/docs/**/*.md
       check_links.py --self-test     check that a tree with dead links fails and one without passes

A link is `[text](target)`, `![alt](target)` or a reference definition `[name]: target`, outside
code spans and fenced code blocks. `http:`, `https:` and `mailto:` targets are not followed; any
other target is a path relative to the file (or, starting with `/`, to ROOT), optionally with
`#anchor`. It is dead when the file or folder does not exist, when it leaves ROOT, or when its
anchor names no heading of the Markdown file it points to (headings get GitHub's anchors:
lower case, punctuation dropped, spaces as `-`, a repeated one `-1`, `-2`, ...; `<a id=..>` and
`<a name=..>` count too). Prints one line per dead link, `FILE:LINE: target: why`, and exits 1
when there is any.
"""
import os
import re
import sys
import tempfile
import urllib.parse

FENCE = re.compile(r"^\s{0,3}(`{3,}|~{3,})")
CODE_SPAN = re.compile(r"(`+)(?:.+?)\1")
# [text](target "title") and ![alt](target); the text may hold one level of brackets
INLINE_LINK = re.compile(r"!?\[(?:[^\[\]]|\[[^\[\]]*\])*\]\(\s*(<[^>]*>|[^\s()]+)(?:\s+(?:\"[^\"]*\"|'[^']*'))?\s*\)")
REFERENCE = re.compile(r"^\s{0,3}\[[^\]]+\]:\s*(<[^>]*>|\S+)")
ATX = re.compile(r"^\s{0,3}(#{1,6})\s+(.*?)\s*#*\s*$")
SETEXT = re.compile(r"^\s{0,3}(=+|-+)\s*$")
HTML_ANCHOR = re.compile(r"<a\s[^>]*\b(?:id|name)\s*=\s*[\"']([^\"']+)[\"']", re.I)
EXTERNAL = ("http:", "https:", "mailto:")


def lines_outside_code(text):
    """(line number, line) of every line outside fenced code blocks"""
    fence = None
    for number, line in enumerate(text.split("\n"), 1):
        m = FENCE.match(line)
        if fence is None and m:
            fence = m.group(1)[0] * 3
            continue
        if fence is not None:
            if line.strip().startswith(fence):
                fence = None
            continue
        yield number, line


def slug(heading):
    """GitHub's anchor of a heading's text"""
    text = re.sub(r"!?\[([^\]]*)\]\([^)]*\)", r"\1", heading)  # a link shows its text only
    text = re.sub(r"<[^>]+>", "", text)  # inline HTML
    text = text.lower()
    text = re.sub(r"[^\w\- ]", "", text)
    return text.replace(" ", "-")


def anchors(path):
    """the anchors a Markdown file defines: its headings' and its HTML anchors"""
    with open(path, encoding="utf-8") as f:
        text = f.read()
    found, seen = set(), {}
    previous = ""
    for _, line in lines_outside_code(text):
        found.update(HTML_ANCHOR.findall(line))
        heading = None
        m = ATX.match(line)
        if m:
            heading = m.group(2)
        elif SETEXT.match(line) and previous.strip() and not previous.lstrip().startswith(("-", "*", "|", "#", ">")):
            heading = previous.strip()
        previous = line
        if heading is None:
            continue
        base = slug(heading)
        n = seen.get(base, 0)
        seen[base] = n + 1
        found.add(base if n == 0 else f"{base}-{n}")
    return found


def markdown_files(root):
    files = [os.path.join(root, "README.md")]
    for directory, _, names in os.walk(os.path.join(root, "docs")):
        files += [os.path.join(directory, n) for n in names if n.endswith(".md")]
    return sorted(f for f in files if os.path.isfile(f))


def targets(text):
    """(line number, target) of every link of a Markdown text"""
    for number, line in lines_outside_code(text):
        line = CODE_SPAN.sub(lambda c: " " * len(c.group(0)), line)
        for m in INLINE_LINK.finditer(line):
            yield number, m.group(1).strip("<>")
        m = REFERENCE.match(line)
        if m:
            yield number, m.group(1).strip("<>")


def why_dead(root, source, target, cache):
    """None when the link resolves, else why not"""
    if target.lower().startswith(EXTERNAL):
        return None
    if re.match(r"^[a-zA-Z][a-zA-Z0-9+.-]*:", target):
        return "not a relative path, nor http(s) or mailto"
    path, _, anchor = target.partition("#")
    path = urllib.parse.unquote(path)
    if not path:
        resolved = source
    elif path.startswith("/"):
        resolved = os.path.normpath(os.path.join(root, path.lstrip("/")))
    else:
        resolved = os.path.normpath(os.path.join(os.path.dirname(source), path))
    if os.path.commonpath([os.path.abspath(root), os.path.abspath(resolved)]) != os.path.abspath(root):
        return "leaves the repository"
    if not os.path.exists(resolved):
        return "no such file or folder"
    if anchor and resolved.endswith(".md") and os.path.isfile(resolved):
        if resolved not in cache:
            cache[resolved] = anchors(resolved)
        if urllib.parse.unquote(anchor).lower() not in cache[resolved]:
            return f"no heading with the anchor #{anchor} in {os.path.relpath(resolved, root)}"
    return None


def check(root):
    """the dead links under root, as lines to print"""
    dead, cache = [], {}
    for source in markdown_files(root):
        with open(source, encoding="utf-8") as f:
            text = f.read()
        for number, target in targets(text):
            why = why_dead(root, source, target, cache)
            if why:
                dead.append(f"{os.path.relpath(source, root)}:{number}: {target}: {why}")
    return dead


def self_test():
    """a tree with one link of each kind that must pass, and each kind of dead link"""
    good = {
        "README.md": "# Top\n\n![shot](docs/a.png) [docs](docs/) [b](docs/b.md#a-b-c--d)\n"
                     "[same](#top) [web](https://example.com/x) [mail](mailto:a@b.c)\n"
                     "`[in code](nowhere.md)`\n\n```\n[in a fence](nowhere.md)\n```\n"
                     "[ref]: docs/b.md#second-1\n",
        "docs/a.png": "",
        "docs/b.md": "# A, b: `c` — d\n\n## Second\n\n## Second\n\n[up](../README.md#top)\n",
    }
    bad = {
        "README.md": ["[gone](docs/nowhere.md)", "![gone](docs/nowhere.png)",
                      "[anchor](docs/b.md#nowhere)", "[own anchor](#nowhere)",
                      "[out](../outside.md)", "[ref]: docs/nowhere.md"],
    }
    with tempfile.TemporaryDirectory() as root:
        for name, text in good.items():
            os.makedirs(os.path.dirname(os.path.join(root, name)) or root, exist_ok=True)
            with open(os.path.join(root, name), "w", encoding="utf-8") as f:
                f.write(text)
        failures = check(root)
        if failures:
            print("self-test: links that resolve were reported dead:", *failures, sep="\n  ")
            return 1
        for link in bad["README.md"]:
            with open(os.path.join(root, "README.md"), "w", encoding="utf-8") as f:
                f.write(good["README.md"] + "\n" + link + "\n")
            if len(check(root)) != 1:
                print(f"self-test: the dead link {link} was not reported once")
                return 1
    print("self-test: every kind of dead link is reported, and links that resolve are not")
    return 0


def main(argv):
    if argv[1:] == ["--self-test"]:
        return self_test()
    if len(argv) != 2:
        print(__doc__.split("\n\n")[1], file=sys.stderr)
        return 2
    root = os.path.abspath(argv[1])
    dead = check(root)
    for line in dead:
        print(line)
    files = len(markdown_files(root))
    print(f"{len(dead)} dead relative links in {files} Markdown files" if dead
          else f"no dead relative link in {files} Markdown files")
    return 1 if dead else 0


if __name__ == "__main__":
    sys.exit(main(sys.argv))
