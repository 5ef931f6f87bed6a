#!/usr/bin/env python3
"""Checks the README's accuracy table against the tables the scripts generate.

usage: check_readme_accuracy.py ROOT

The table under the README's "## Accuracy" heading holds, per run (a CARMEN log or a building),
numbers copied from docs/accuracy/summary.md (scripts/reproduce_results.sh, a packet every 6 s)
and docs/accuracy/periods.md (scripts/reproduce_periods.sh, "## A packet every N s"). Each README
column says where it comes from: "every N s" in its header picks the periods table of N s, else
the summary; "extrapolation", "pursuit" or "spreads" picks the generated column of PSS against
extrapolation or pursuit, or within 2 spreads. A cell must equal the generated cell's leading
value ("0.35" of "0.35 (0.31–0.38)"); "—" must stand where the generated table has no such run.
A column named for an intent regime ("waypoint:8", "stop", "none", "stop + plan 30") picks that
regime's column of docs/accuracy/regimes.md's summary (PSS / extrapolation from 6 s; a place
"(held out)" there is the same run). Every run of the summary must have its row. A column of
another kind is an error until this script knows where it is measured. Prints what differs and
exits 1 when anything does.
"""
import os
import re
import sys

GENERATED_COLUMNS = {
    "extrapolation": "PSS / extrapolation from 6 s (95%)",
    "pursuit": "PSS / pursuit from 6 s",
    "spreads": "within 2 spreads, 2–20 s",
}
REGIME_COLUMNS = {
    "waypoint:8": "waypoint-8",
    "stop": "stop",
    "none": "none",
    "stop + plan 30": "stop-plan-30",
}
HELD_OUT = " (held out)"
ABSENT = "—"


def cells(line):
    return [c.strip() for c in line.strip().strip("|").split("|")]


def first_table(lines):
    """(header, rows) of the first Markdown table in lines"""
    start = next(i for i, l in enumerate(lines) if l.startswith("|"))
    header = cells(lines[start])
    rows = []
    for line in lines[start + 2:]:
        if not line.startswith("|"):
            break
        rows.append(cells(line))
    return header, rows


def section(lines, heading):
    """the lines after a heading, up to the next heading of the same or a higher level"""
    level = len(heading) - len(heading.lstrip("#"))
    start = lines.index(heading) + 1
    end = next((i for i in range(start, len(lines))
                if re.match(r"#{1,%d} " % level, lines[i])), len(lines))
    return lines[start:end]


def by_run(header, rows):
    return {row[0]: dict(zip(header, row)) for row in rows}


def leading_value(cell):
    return cell.split(" (")[0].strip()


def main(argv):
    if len(argv) != 2:
        print(__doc__.split("\n\n")[1], file=sys.stderr)
        return 2
    root = argv[1]
    read = lambda *p: open(os.path.join(root, *p), encoding="utf-8").read().split("\n")
    readme_header, readme_rows = first_table(section(read("README.md"), "## Accuracy"))
    summary_lines = read("docs", "accuracy", "summary.md")
    periods_lines = read("docs", "accuracy", "periods.md")
    generated = {None: by_run(*first_table(summary_lines))}
    regime_header, regime_rows = first_table(read("docs", "accuracy", "regimes.md"))
    for row in regime_rows:
        row[0] = row[0].removesuffix(HELD_OUT)
    regimes = by_run(regime_header, regime_rows)

    errors = []
    checked = 0
    for column in readme_header[1:]:
        if column in REGIME_COLUMNS:
            for row in readme_rows:
                run, shown = row[0].removesuffix(HELD_OUT), dict(zip(readme_header, row))[column]
                generated_cell = regimes.get(run, {}).get(REGIME_COLUMNS[column], ABSENT)
                expected = ABSENT if generated_cell in (ABSENT, "–") else leading_value(
                    generated_cell.split(",")[0])
                checked += expected != ABSENT
                if shown != expected:
                    errors.append(f"README {run}, '{column}': {shown}, "
                                  f"docs/accuracy/regimes.md says {expected}")
            continue
        period = re.search(r"every (\d+) s", column)
        kind = next((k for k in GENERATED_COLUMNS if k in column), None)
        if kind is None:
            errors.append(f"README column '{column}': not known where it is measured "
                          "(teach tests/docs/check_readme_accuracy.py)")
            continue
        key = period.group(1) if period else None
        if key not in generated:
            generated[key] = by_run(*first_table(section(periods_lines, f"## A packet every {key} s")))
        table = generated[key]
        source = f"docs/accuracy/periods.md (every {key} s)" if key else "docs/accuracy/summary.md"
        for row in readme_rows:
            values = dict(zip(readme_header, row))
            run, shown = row[0].removesuffix(HELD_OUT), values[column]
            if run not in table:
                if shown != ABSENT:
                    errors.append(f"README {run}, '{column}': {shown}, but {source} has no {run}")
                continue
            expected = leading_value(table[run][GENERATED_COLUMNS[kind]])
            checked += 1
            if shown != expected:
                errors.append(f"README {run}, '{column}': {shown}, {source} says {expected}")
    missing = sorted(set(generated[None]) - {row[0].removesuffix(HELD_OUT) for row in readme_rows})
    errors += [f"README: no row for {run} of docs/accuracy/summary.md" for run in missing]

    for e in errors:
        print(e)
    if errors:
        return 1
    print(f"the README's accuracy table: {checked} numbers, each as generated")
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv))
