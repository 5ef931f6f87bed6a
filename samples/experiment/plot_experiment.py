#!/usr/bin/env python3
"""Plots of a `pss experiment` output folder, after the paper's Figures 5, 6, 7, 9 and 10.

usage: plot_experiment.py DIR

Reads DIR/results.json, DIR/map.yaml (+ its PGM) and DIR/runs/0/*.jsonl; writes
DIR/trajectories.png (Figures 5 and 6: extrapolation's and PSS's trajectories, those of the two
that were scored; none when neither was), DIR/gap_closeup.png (Figure 7: the truth and those
two over the longest gap), DIR/displacement_by_gap.png (Figure 9) and
DIR/displacement_by_distance.png (Figure 10), these two with every predictor scored.
"""
import json
import os
import sys

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402

COLOURS = {"true": "#222222", "pss": "#1f77b4", "extrapolation": "#d62728", "pursuit": "#2ca02c",
           "oracle": "#9467bd"}
LABELS = {"true": "true robot", "pss": "PSS", "extrapolation": "extrapolation", "pursuit": "planner pursuit",
          "oracle": "oracle (true route)"}


def read_jsonl(path):
    with open(path) as f:
        return [json.loads(line) for line in f if line.strip()]


def read_map(folder):
    """The occupancy grid written by pss experiment: (rows top first, origin, cell size)."""
    meta = {}
    with open(os.path.join(folder, "map.yaml")) as f:
        for line in f:
            key, _, value = line.partition(":")
            meta[key.strip()] = value.strip()
    with open(os.path.join(folder, meta["image"]), "rb") as f:
        data = f.read()
    header = data.split(b"\n", 3)
    width, height = (int(v) for v in header[1].split())
    pixels = header[3]
    rows = [list(pixels[r * width:(r + 1) * width]) for r in range(height)]
    origin = [float(v) for v in meta["origin"].strip("[]").split(",")]
    return rows, origin, float(meta["resolution"])


def draw_map(ax, grid):
    rows, origin, cell = grid
    height, width = len(rows), len(rows[0])
    extent = [origin[0], origin[0] + width * cell, origin[1], origin[1] + height * cell]
    ax.imshow(rows, cmap="gray", vmin=0, vmax=255, extent=extent, interpolation="nearest")
    ax.set_aspect("equal")
    ax.set_xlabel("x (m)")
    ax.set_ylabel("y (m)")


# the paper's trajectory figures, for those of their predictors that were scored
FIGURES = [("extrapolation", "Figure 5: trajectory estimated by extrapolation"),
           ("pss", "Figure 6: trajectory predicted by PSS")]


def trajectories(folder, grid, run):
    truth, syncs = run["truth"], run["syncs"]
    figures = [(name, title) for name, title in FIGURES if name in run]
    stale = os.path.join(folder, "trajectories.png")
    if not figures:
        if os.path.exists(stale):
            os.remove(stale)  # (of an earlier scoring, not of this one)
        return
    fig, axes = plt.subplots(len(figures), 1, figsize=(12, 4.5 * len(figures)), squeeze=False)
    for ax, (name, title) in zip(axes[:, 0], figures):
        draw_map(ax, grid)
        ax.plot([s["x"] for s in truth], [s["y"] for s in truth], color=COLOURS["true"], lw=1.2,
                label=LABELS["true"])
        # one line per packet: break it where the prediction jumps to a new sync
        xs, ys, last = [], [], None
        for p in run[name]:
            if last is not None and p["since_sync"] < last:
                xs.append(float("nan"))
                ys.append(float("nan"))
            xs.append(p["x"])
            ys.append(p["y"])
            last = p["since_sync"]
        ax.plot(xs, ys, color=COLOURS[name], lw=1.0, label=LABELS[name])
        ax.plot([s["pose"]["x"] for s in syncs], [s["pose"]["y"] for s in syncs], "o", ms=3,
                color="#ff9900", label="packets received")
        ax.set_title(title + " (run 0)")
        ax.legend(loc="upper right", fontsize=8)
    fig.tight_layout()
    fig.savefig(os.path.join(folder, "trajectories.png"), dpi=110)
    plt.close(fig)


def gap_closeup(folder, grid, run):
    syncs, truth = run["syncs"], run["truth"]
    if len(syncs) < 2:
        return
    # the longest gap between two packets that arrived
    k = max(range(len(syncs) - 1), key=lambda i: syncs[i + 1]["stamp"] - syncs[i]["stamp"])
    t0, t1 = syncs[k]["stamp"], syncs[k + 1]["stamp"]
    window = lambda rows, key: [r for r in rows if t0 <= r[key] < t1]
    seg = {"true": window(truth, "t")}
    for name, _ in FIGURES:
        if name in run:
            seg[name] = window(run[name], "t")
    xs = [r["x"] for rows in seg.values() for r in rows]
    ys = [r["y"] for rows in seg.values() for r in rows]
    if not xs:
        return
    pad = 1.5
    fig, axes = plt.subplots(1, len(seg), figsize=(13.0 * len(seg) / 3, 4.8), squeeze=False)
    for ax, name in zip(axes[0], seg):
        draw_map(ax, grid)
        rows = seg[name]
        ax.plot([r["x"] for r in rows], [r["y"] for r in rows], color=COLOURS[name], lw=2)
        ax.plot([rows[0]["x"]], [rows[0]["y"]], "o", color="#ff9900") if rows else None
        ax.set_xlim(min(xs) - pad, max(xs) + pad)
        ax.set_ylim(min(ys) - pad, max(ys) + pad)
        ax.set_title(LABELS[name])
    fig.suptitle("Figure 7: the longest gap of run 0, %.1f s without a packet (from t = %.1f s)" % (t1 - t0, t0))
    fig.tight_layout()
    fig.savefig(os.path.join(folder, "gap_closeup.png"), dpi=110)
    plt.close(fig)


def displacement(folder, results, key, xlabel, title, filename):
    fig, ax = plt.subplots(figsize=(8, 5))
    names = list(results["predictors"].keys())
    for i, name in enumerate(names):
        bins = [b for b in results["predictors"][name][key] if b["n"] > 0]
        width = bins[0]["to"] - bins[0]["from"] if bins else 1.0
        offset = (i - (len(names) - 1) / 2) * width * 0.12
        ax.errorbar([(b["from"] + b["to"]) / 2 + offset for b in bins], [b["mean"] for b in bins],
                    yerr=[b["ci95"] for b in bins], fmt="o-", ms=4, capsize=3,
                    color=COLOURS.get(name, None), label=LABELS.get(name, name))
    ax.set_xlabel(xlabel)
    ax.set_ylabel("average displacement (m)")
    ax.set_title(title)
    ax.grid(alpha=0.3)
    ax.legend()
    fig.tight_layout()
    fig.savefig(os.path.join(folder, filename), dpi=110)
    plt.close(fig)


def main():
    if len(sys.argv) != 2:
        print("usage: plot_experiment.py DIR", file=sys.stderr)
        return 2
    folder = sys.argv[1]
    with open(os.path.join(folder, "results.json")) as f:
        results = json.load(f)
    grid = read_map(folder)
    run_dir = os.path.join(folder, "runs", "0")
    run = {"truth": read_jsonl(os.path.join(run_dir, "truth.jsonl")),
           "syncs": read_jsonl(os.path.join(run_dir, "syncs.jsonl"))}
    for name in results["predictors"]:
        run[name] = read_jsonl(os.path.join(run_dir, name + ".jsonl"))
    trajectories(folder, grid, run)
    gap_closeup(folder, grid, run)
    period = results.get("period", 6)
    displacement(folder, results, "by_gap", "time since the last packet (s)",
                 "Figure 9: average displacement by transmission gap (%d runs, packet every %g s)"
                 % (results["runs"], period), "displacement_by_gap.png")
    displacement(folder, results, "by_distance", "distance travelled since the last packet (m)",
                 "Figure 10: average displacement by distance travelled", "displacement_by_distance.png")
    return 0


if __name__ == "__main__":
    sys.exit(main())
