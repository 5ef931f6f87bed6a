#!/usr/bin/env python3
"""Tables of several `pss evaluate` / `pss experiment` folders, for the README and docs/.

usage: summarize_results.py NAME=DIR [NAME=DIR ...]

Prints markdown: the issue's targets per folder (pooled ratio from 6 s against extrapolation,
the bins where PSS is worse than extrapolation, or than planner pursuit from 4 s, by the paired
difference's 95% interval over gaps, and the spread's calibration from 2 s: its range and the
bins outside the target 85–98%, each with its 95% interval over gaps and its gaps, marked
"beyond" where that interval does not reach the band either), then per folder
the mean displacement by gap bin of PSS, extrapolation and pursuit.
"""
import json
import os
import sys


def load(path):
    with open(os.path.join(path, "results.json")) as f:
        return json.load(f)


def worse_bins(comparison, first):
    bins = comparison["by_gap"]
    return [b for b in bins if b["from"] >= first and b["verdict"] == "worse"]


def fmt_bins(bins):
    return ", ".join("%g–%g" % (b["from"], b["to"]) for b in bins) if bins else "none"


def outside_band(bins, lo=0.85, hi=0.98):
    out = []
    for b in bins:
        share = b["within_2_spread"]
        if lo <= share <= hi:
            continue
        # (results.json written before the interval was: the half-width either side)
        half = b.get("within_2_spread_ci95", 0.0)
        low, high = b.get("within_2_spread_interval", (share - half, share + half))
        # three decimals: a share of 0.849 is outside the band, though it rounds to 0.85
        out.append("%g–%g %.3f (%.2f–%.2f, %d)%s" % (b["from"], b["to"], share, low, high, b["n"],
                                                    "" if low <= hi and high >= lo else " beyond"))
    return ", ".join(out) if out else "none"


def main():
    folders = [arg.split("=", 1) for arg in sys.argv[1:]]
    if not folders:
        print(__doc__, file=sys.stderr)
        return 2
    results = [(name, load(path)) for name, path in folders]

    print("| runs | PSS / extrapolation from 6 s (95%) | PSS / pursuit from 6 s | worse than "
          "extrapolation | worse than pursuit (from 4 s) | within 2 spreads, 2–20 s | "
          "bins outside 85–98% (95% interval, n gaps) |")
    print("|---|---|---|---|---|---|---|")
    for name, r in results:
        c = r["comparisons"]
        ext = c["pss_vs_extrapolation"]
        pur = c.get("pss_vs_pursuit")
        calibrated = [b for b in r["predictors"]["pss"]["by_gap"][2:]
                      if b.get("within_2_spread") is not None and b["n"] > 0]
        within = [b["within_2_spread"] for b in calibrated]
        calib = "%.2f–%.2f" % (min(within), max(within)) if within else "–"
        print("| %s | %.2f (%.2f–%.2f) | %s | %s | %s | %s | %s |" % (
            name, ext["ratio_6s"], ext["ratio_6s_ci95"][0], ext["ratio_6s_ci95"][1],
            "%.2f" % pur["ratio_6s"] if pur else "–", fmt_bins(worse_bins(ext, 0)),
            fmt_bins(worse_bins(pur, 4)) if pur else "–", calib,
            outside_band(calibrated) if calibrated else "–"))
    print()
    for name, r in results:
        p = r["predictors"]
        names = [n for n in ("pss", "extrapolation", "pursuit") if n in p]
        print("**%s** — mean displacement (m) by time since the last packet (n gaps)\n" % name)
        print("| gap (s) | " + " | ".join("%d–%d" % (k, k + 1) for k in range(20)) + " |")
        print("|---|" + "---|" * 20)
        for n in names:
            cells = ["%.2f" % b["mean"] if b["samples"] else "–" for b in p[n]["by_gap"]]
            print("| %s | %s |" % (n, " | ".join(cells)))
        print("| n | %s |" % " | ".join(str(b["n"]) for b in p["pss"]["by_gap"]))
        print()
    return 0


if __name__ == "__main__":
    sys.exit(main())
