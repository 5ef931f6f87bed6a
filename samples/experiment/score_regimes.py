#!/usr/bin/env python3
"""Scores evaluated runs in the bins of the intent regimes' protocol (docs/accuracy/).

Usage: score_regimes.py [--json OUT.json] NAME=DIR [NAME=DIR ...]

Each DIR is a folder `pss evaluate` (or `pss experiment`) wrote: DIR/runs/K/truth.jsonl and
DIR/runs/K/<predictor>.jsonl. Per DIR and predictor: the mean displacement from the truth in the
bins 0-1, 1-2, 2-3, 3-4, 4-6, 6-8, 8-10, 10-12, 12-15 and 15-20 s after the packet, with its 95%
half-width over samples (1.96 sd / sqrt(n)) and, more honestly, over 60 s blocks of log time (the
runs of one log are phase shifts of one trajectory: their samples at one time are not
independent); the pooled mean from 6 s, and PSS over extrapolation and over oracle from 6 s with a
block bootstrap interval (2000 resamples of the blocks, seeded). A bin is "worse" where PSS's mean
lies above the other's mean plus the other's half-width over samples (bins of >= 100 samples).
Prints a summary (a row per place, a column per regime: NAME is PLACE/REGIME; places in --held-out
are marked) and then one markdown table per DIR, and writes everything as JSON with --json.
"""
import bisect
import json
import math
import random
import sys
from pathlib import Path

BINS = [(0, 1), (1, 2), (2, 3), (3, 4), (4, 6), (6, 8), (8, 10), (10, 12), (12, 15), (15, 20)]
BLOCK = 60.0  # s of log time
POOLED_FROM = 6.0
RESAMPLES = 2000
LEAST = 100  # samples a bin needs to be judged


def read_jsonl(path):
    with open(path) as f:
        return [json.loads(line) for line in f if line.strip()]


def truth_at(ts, xs, ys, t):
    i = bisect.bisect_left(ts, t)
    if i <= 0:
        return xs[0], ys[0]
    if i >= len(ts):
        return xs[-1], ys[-1]
    f = (t - ts[i - 1]) / (ts[i] - ts[i - 1]) if ts[i] > ts[i - 1] else 1.0
    return xs[i - 1] + f * (xs[i] - xs[i - 1]), ys[i - 1] + f * (ys[i] - ys[i - 1])


def samples_of(folder):
    """Per predictor: a list of (gap, block, error) over every run."""
    out = {}
    for run in sorted((folder / "runs").iterdir(), key=lambda p: int(p.name) if p.name.isdigit() else -1):
        if not run.name.isdigit():
            continue
        truth = read_jsonl(run / "truth.jsonl")
        ts = [s["t"] for s in truth]
        xs = [s["x"] for s in truth]
        ys = [s["y"] for s in truth]
        for f in sorted(run.glob("*.jsonl")):
            if f.name in ("truth.jsonl", "syncs.jsonl"):
                continue
            rows = out.setdefault(f.stem, [])
            for line in read_jsonl(f):
                x, y = truth_at(ts, xs, ys, line["t"])
                rows.append((line["since_sync"], math.floor(line["t"] / BLOCK),
                             math.hypot(line["x"] - x, line["y"] - y)))
    return out


def block_half_width(values_by_block, mean, n):
    """1.96 cluster-robust standard errors of a mean, the blocks as clusters."""
    g = len(values_by_block)
    if g < 2 or n == 0:
        return 0.0
    r2 = sum((s - mean * c) ** 2 for s, c in values_by_block.values())
    return 1.96 * math.sqrt(g / (g - 1) * r2) / n


def bin_stats(rows, lo, hi):
    errors = [e for gap, _, e in rows if lo <= gap < hi]
    n = len(errors)
    if n == 0:
        return {"from": lo, "to": hi, "n": 0, "mean": None, "ci95": None, "ci95_blocks": None}
    mean = sum(errors) / n
    sd = math.sqrt(sum((e - mean) ** 2 for e in errors) / (n - 1)) if n > 1 else 0.0
    blocks = {}
    for gap, b, e in rows:
        if lo <= gap < hi:
            s, c = blocks.get(b, (0.0, 0))
            blocks[b] = (s + e, c + 1)
    return {"from": lo, "to": hi, "n": n, "mean": mean, "ci95": 1.96 * sd / math.sqrt(n),
            "ci95_blocks": block_half_width(blocks, mean, n)}


def pooled_ratio(a_rows, b_rows, seed):
    """The ratio of two predictors' means from 6 s (paired: the same samples in the same order),
    with its block bootstrap 95% interval."""
    blocks = {}
    for (gap, block, ea), (_, _, eb) in zip(a_rows, b_rows):
        if POOLED_FROM <= gap < 20.0:
            s = blocks.setdefault(block, [0.0, 0.0])
            s[0] += ea
            s[1] += eb
    if not blocks:
        return None
    sums = [blocks[k] for k in sorted(blocks)]
    total_a = sum(s[0] for s in sums)
    total_b = sum(s[1] for s in sums)
    ratio = total_a / total_b if total_b > 0 else None
    rng = random.Random(seed)
    ratios = []
    for _ in range(RESAMPLES):
        xa = xb = 0.0
        for _ in range(len(sums)):
            s = sums[rng.randrange(len(sums))]
            xa += s[0]
            xb += s[1]
        if xb > 0:
            ratios.append(xa / xb)
    ratios.sort()
    lo = ratios[int(0.025 * (len(ratios) - 1))] if ratios else None
    hi = ratios[int(0.975 * (len(ratios) - 1))] if ratios else None
    return {"ratio": ratio, "ci95_blocks": [lo, hi]}


def score(folder, seed=1):
    samples = samples_of(folder)
    result = {"predictors": {}, "ratios": {}, "worse": {}}
    for name, rows in samples.items():
        result["predictors"][name] = {
            "bins": [bin_stats(rows, lo, hi) for lo, hi in BINS],
            "from_6s": (lambda e: sum(e) / len(e) if e else None)(
                [e for gap, _, e in rows if POOLED_FROM <= gap < 20.0]),
        }
    if "pss" in samples:
        for other in ("extrapolation", "oracle", "pursuit"):
            if other not in samples:
                continue
            result["ratios"][other] = pooled_ratio(samples["pss"], samples[other], seed)
            worse = []
            for p, o in zip(result["predictors"]["pss"]["bins"],
                            result["predictors"][other]["bins"]):
                if p["n"] >= LEAST and o["n"] >= LEAST and p["mean"] > o["mean"] + o["ci95"]:
                    worse.append("%g-%g" % (p["from"], p["to"]))
            result["worse"][other] = worse
    return result


def fmt(x, digits=3):
    return "–" if x is None else ("%." + str(digits) + "f") % x


def markdown(name, r):
    names = [n for n in ("pss", "extrapolation", "pursuit", "oracle") if n in r["predictors"]]
    lines = ["#### " + name, "", "| s after the packet | samples | " + " | ".join(names) + " |",
             "|---|---|" + "---|" * len(names)]
    for k, (lo, hi) in enumerate(BINS):
        row = ["%g–%g" % (lo, hi), str(r["predictors"][names[0]]["bins"][k]["n"])]
        for n in names:
            b = r["predictors"][n]["bins"][k]
            row.append("%s ± %s" % (fmt(b["mean"]), fmt(b["ci95_blocks"])))
        lines.append("| " + " | ".join(row) + " |")
    lines.append("")
    for other, q in r["ratios"].items():
        if q:
            lines.append("PSS / %s from 6 s: %s (95%% over 60 s blocks %s–%s); worse in: %s" % (
                other, fmt(q["ratio"]), fmt(q["ci95_blocks"][0]), fmt(q["ci95_blocks"][1]),
                ", ".join(r["worse"][other]) or "no bin"))
            lines.append("")
    return "\n".join(lines)


def summary(everything, held_out):
    places, regimes = [], []
    for name in everything:
        place, _, regime = name.partition("/")
        if place not in places:
            places.append(place)
        if regime not in regimes:
            regimes.append(regime)
    lines = ["PSS / extrapolation pooled from 6 s (95% over 60 s blocks), PSS / oracle and PSS / "
             "pursuit; the bins "
             "where PSS is worse than extrapolation (mean above its mean plus its half-width over "
             "samples, bins of >= 100 samples).", "",
             "| place | " + " | ".join(regimes) + " |", "|---|" + "---|" * len(regimes)]
    for place in places:
        row = [place + (" (held out)" if place in held_out else "")]
        for regime in regimes:
            r = everything.get(place + "/" + regime)
            q = r and r["ratios"].get("extrapolation")
            if not q:
                row.append("–")
                continue
            o = r["ratios"].get("oracle")
            cell = "%s (%s–%s)" % (fmt(q["ratio"], 2), fmt(q["ci95_blocks"][0], 2),
                                   fmt(q["ci95_blocks"][1], 2))
            if o:
                cell += ", %s × oracle" % fmt(o["ratio"], 2)
            u = r["ratios"].get("pursuit")
            if u:
                cell += ", %s × pursuit" % fmt(u["ratio"], 2)
            worse = r["worse"].get("extrapolation")
            cell += "; worse " + ", ".join(worse) + " s" if worse else ""
            row.append(cell)
        lines.append("| " + " | ".join(row) + " |")
    # a destination must not make the prediction worse than none: stop against none, bin by bin
    lines += ["", "PSS with `stop` against PSS with `none`, the bins where it is worse (as above):", ""]
    for place in places:
        stop, none = everything.get(place + "/stop"), everything.get(place + "/none")
        if not stop or not none:
            continue
        worse = ["%g-%g" % (a["from"], a["to"])
                 for a, b in zip(stop["predictors"]["pss"]["bins"], none["predictors"]["pss"]["bins"])
                 if a["n"] >= LEAST and b["n"] >= LEAST and a["mean"] > b["mean"] + b["ci95"]]
        lines.append("- %s%s: %s" % (place, " (held out)" if place in held_out else "",
                                     ", ".join(worse) + " s" if worse else "no bin"))
    return "\n".join(lines) + "\n"


def main(argv):
    out_json = None
    held_out = []
    while len(argv) >= 2 and argv[0] in ("--json", "--held-out"):
        if argv[0] == "--json":
            out_json = argv[1]
        else:
            held_out = argv[1].split(",")
        argv = argv[2:]
    if not argv:
        print(__doc__, file=sys.stderr)
        return 2
    everything = {}
    for entry in argv:
        name, _, folder = entry.partition("=")
        everything[name] = score(Path(folder))
    print(summary(everything, held_out))
    for name, r in everything.items():
        print(markdown(name, r))
    if out_json:
        with open(out_json, "w") as f:
            json.dump(everything, f, indent=1)
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
