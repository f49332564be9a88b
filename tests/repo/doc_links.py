#!/usr/bin/python3
"""Every relative link in README.md, CHANGELOG.md and docs/**/*.md resolves.

Usage: /usr/bin/python3 tests/repo/doc_links.py REPOSITORY_ROOT [FILE.md ...]

For each Markdown link or image, `[text](target)` and `![alt](target)`, outside code spans and
fenced code blocks:
- a target with a scheme (`https:`, `mailto:`) is left alone (no network here);
- a path, relative to the linking file (or to the repository root with a leading `/`), must name a
  file or folder of the working tree that stays inside the repository;
- a `#anchor` must name a heading of the target Markdown file (or of the linking file for a bare
  `#anchor`), by GitHub's rule: the heading's text lowercased, every character that is not a
  letter, digit, mark, `_`, `-` or space dropped, spaces turned into `-`, and `-1`, `-2` ... added
  to repeats; explicit `<a name="...">` / `id="..."` anchors count too.
Also: no line holds a control character other than tab (an escape such as `\\v` or `\\f` that a
script wrote unescaped into TeX turns `\\varepsilon` into a vertical tab and "arepsilon").
Prints one line per broken link or control character (file:line: target: why) and exits 1 if there
is any.
"""

import pathlib
import re
import sys
import unicodedata

root = pathlib.Path(sys.argv[1]).resolve()
if len(sys.argv) > 2:
    files = [pathlib.Path(f).resolve() for f in sys.argv[2:]]
else:
    files = [p for p in [root / "README.md", root / "CHANGELOG.md"] if p.exists()]
    files += sorted((root / "docs").rglob("*.md"))

LINK = re.compile(r"!?\[(?:[^\[\]]|\[[^\[\]]*\])*\]\(\s*<?([^()\s<>]*(?:\([^()\s]*\)[^()\s<>]*)*)>?"
                  r"(?:\s+\"[^\"]*\")?\s*\)")
FENCE = re.compile(r"^\s*(```|~~~)")
CODE_SPAN = re.compile(r"(`+)(.+?)\1")


def slug(text):
    # Rendered text: inline code keeps its content, links their text, emphasis loses its marks.
    text = re.sub(r"!?\[([^\]]*)\]\([^)]*\)", r"\1", text)
    text = text.replace("`", "")
    text = re.sub(r"(\*\*|__|\*|_)(?=\S)(.+?)(?<=\S)\1", r"\2", text)
    text = re.sub(r"<[^>]+>", "", text)
    out = []
    for ch in text.strip().lower():
        cat = unicodedata.category(ch)
        if ch in " -_" or cat[0] in "LMN":
            out.append(ch)
    return "".join(out).replace(" ", "-")


anchor_cache = {}


def anchors(path):
    if path not in anchor_cache:
        found, seen, fenced = set(), {}, False
        for line in path.read_text(encoding="utf-8").splitlines():
            if FENCE.match(line):
                fenced = not fenced
                continue
            if fenced:
                continue
            m = re.match(r"^ {0,3}(#{1,6})\s+(.*?)\s*#*\s*$", line)
            if m:
                s = slug(m.group(2))
                n = seen.get(s, 0)
                seen[s] = n + 1
                found.add(s if n == 0 else f"{s}-{n}")
            for a in re.finditer(r"<a\s+(?:name|id)=\"([^\"]+)\"", line):
                found.add(a.group(1))
        anchor_cache[path] = found
    return anchor_cache[path]


broken = []
count = 0
for f in files:
    fenced = False
    for lineno, line in enumerate(f.read_text(encoding="utf-8").splitlines(), 1):
        if FENCE.match(line):
            fenced = not fenced
            continue
        if fenced:
            continue
        visible = CODE_SPAN.sub(lambda m: " " * len(m.group(0)), line)
        for m in LINK.finditer(visible):
            target = m.group(1)
            if not target or re.match(r"^[a-zA-Z][a-zA-Z0-9+.-]*:", target):
                continue
            count += 1
            where = f"{f.relative_to(root)}:{lineno}: {target}"
            path_part, _, anchor = target.partition("#")
            if path_part:
                base = root if path_part.startswith("/") else f.parent
                dest = (base / path_part.lstrip("/")).resolve()
                if root != dest and root not in dest.parents:
                    broken.append(f"{where}: leaves the repository")
                    continue
                if not dest.exists():
                    broken.append(f"{where}: no such file or folder")
                    continue
            else:
                dest = f
            if anchor:
                if dest.is_dir() and (dest / "README.md").exists():
                    dest = dest / "README.md"
                if dest.suffix != ".md":
                    broken.append(f"{where}: an anchor into a file that is not Markdown")
                elif anchor not in anchors(dest):
                    broken.append(f"{where}: no heading #{anchor} in {dest.relative_to(root)}")

CONTROL = re.compile(r"[\x00-\x08\x0b-\x1f\x7f]")
controls = 0
for f in files:
    text = f.read_text(encoding="utf-8").replace("\r\n", "\n")
    for n, line in enumerate(text.split("\n"), start=1):
        m = CONTROL.search(line)
        if m:
            controls += 1
            broken.append(f"{f}:{n}: control character {ord(m.group()):#04x} "
                          f"at column {m.start() + 1}")

for b in broken:
    print(b)
if broken:
    print(f"{len(broken) - controls} of {count} relative links in {len(files)} files do not resolve; "
          f"{controls} lines with a control character")
    sys.exit(1)
print(f"all {count} relative links in {len(files)} files resolve")
