#!/usr/bin/env python3
"""Checks that geomhair's areas depend downwards only, as docs/architecture.md's table says.

Every header in include/geomhair/<area>/ may include geomhair headers of its own area and of the
areas its row of the table lists. An include of any other area, of an umbrella header, or of a
geomhair header by <geomhair/...> (inside the library includes are relative) fails, naming the
file and line.
"""
import os
import re
import sys

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
INCLUDE = os.path.join(ROOT, "include", "geomhair")
DOC = os.path.join(ROOT, "docs", "architecture.md")
INCLUDE_RE = re.compile(r'^\s*#\s*include\s*([<"])([^>"]+)[>"]')


def allowed_table():
    """{area: set of areas it may include}, from the doc's three-column table."""
    table = {}
    with open(DOC, encoding="utf-8") as f:
        for line in f:
            if not line.startswith("|"):
                continue
            cells = [c.strip() for c in line.strip().strip("|").split("|")]
            if len(cells) != 3 or cells[0] == "area" or set(cells[0]) <= set("-"):
                continue
            table[cells[0]] = set() if cells[2].startswith("(") else set(re.findall(r"[a-z]+", cells[2]))
    return table


def main():
    table = allowed_table()
    areas = sorted(d for d in os.listdir(INCLUDE) if os.path.isdir(os.path.join(INCLUDE, d)))
    problems = []
    for area in areas:
        if area not in table:
            problems.append("docs/architecture.md: no row for the area " + area)
            continue
        ok = table[area] | {area}
        for dirpath, _, files in sorted(os.walk(os.path.join(INCLUDE, area))):
            for name in sorted(files):
                if not name.endswith(".hpp"):
                    continue
                path = os.path.join(dirpath, name)
                rel = os.path.relpath(path, ROOT)
                with open(path, encoding="utf-8", errors="replace") as f:
                    for number, line in enumerate(f, 1):
                        m = INCLUDE_RE.match(line)
                        if not m:
                            continue
                        bracket, target = m.group(1), m.group(2)
                        if bracket == "<":
                            if target.startswith("geomhair/"):
                                problems.append("%s:%d: includes <%s>: inside the library, use a relative path" % (rel, number, target))
                            continue
                        resolved = os.path.normpath(os.path.join(dirpath, target))
                        if not resolved.startswith(INCLUDE + os.sep):
                            continue
                        target_area = os.path.relpath(resolved, INCLUDE).split(os.sep)[0]
                        if target_area.endswith(".hpp"):
                            problems.append("%s:%d: includes the umbrella header %s" % (rel, number, target_area))
                        elif target_area not in ok:
                            problems.append("%s:%d: %s may not include %s (docs/architecture.md)" % (rel, number, area, target))
    for p in problems:
        print(p)
    if problems:
        return 1
    print("layers: %d areas, every include points downwards" % len(areas))
    return 0


if __name__ == "__main__":
    sys.exit(main())
