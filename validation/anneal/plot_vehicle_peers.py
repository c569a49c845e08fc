#!/usr/bin/env python3
"""Best-so-far ob against evaluations on the vehicle objective: ours against the peers.

Reads `vehicle_peers.json` (written by `vehicle_peers.py`) and the `evaluations.csv` of an
`optimise` run on the same objective, parameters and budget (its `annealing` rows, in
evaluation order), and writes one SVG with a logarithmic evaluation axis. Standard library
only, so it runs with any Python 3:

    python3 validation/anneal/plot_vehicle_peers.py validation/anneal/vehicle_peers.json \\
        out/optimise/evaluations.csv docs/figures/vehicle_peers.svg
"""

import csv
import json
import math
import sys

WIDTH, HEIGHT = 760, 440
LEFT, RIGHT, TOP, BOTTOM = 80, 200, 40, 60
COLOURS = ["#1f77b4", "#ff7f0e", "#2ca02c", "#d62728", "#9467bd", "#8c564b"]


def ours(path):
    """Best-so-far (evaluations, ob) of the annealing rows of an evaluations.csv."""
    curve, best, n = [], math.inf, 0
    with open(path) as fh:
        for row in csv.DictReader(fh):
            if row["stage"] != "annealing":
                continue
            n += 1
            ob = float(row["ob"]) if row["status"] == "ok" else math.inf
            if ob < best:
                best = ob
                curve.append((n, best))
    return curve, n


def steps(curve, n_max):
    """A best-so-far staircase from the improvement points, extended to n_max."""
    points = []
    for k, (n, ob) in enumerate(curve):
        if k > 0:
            points.append((n, curve[k - 1][1]))
        points.append((n, ob))
    if curve:
        points.append((n_max, curve[-1][1]))
    return points


def main():
    peers_path, evaluations_path, out_path = sys.argv[1:4]
    with open(peers_path) as fh:
        peers = json.load(fh)
    budget = peers["budget"]
    series = []
    curve, _ = ours(evaluations_path)
    series.append((f"monorail efficient (final {curve[-1][1]:.4f})", steps(curve, budget)))
    for run in peers["runs"]:
        c = [tuple(p) for p in run["curve"] if math.isfinite(p[1])]
        name = {"dual_annealing": "scipy dual_annealing", "cma": "pycma CMA-ES"}[run["method"]]
        series.append((f"{name} seed {run['seed']} (final {run['best_ob']:.4f})",
                       steps(c, budget)))
    # Axes: log10 evaluations from 1 to the budget; ob from just below the best to 1.05.
    lo = min(ob for _, pts in series for _, ob in pts)
    y_min = math.floor(lo * 50) / 50
    y_max = 1.05
    x_max = math.log10(budget)

    def px(n):
        return LEFT + (WIDTH - LEFT - RIGHT) * math.log10(max(n, 1)) / x_max

    def py(ob):
        ob = min(max(ob, y_min), y_max)
        return TOP + (HEIGHT - TOP - BOTTOM) * (y_max - ob) / (y_max - y_min)

    out = [f'<svg xmlns="http://www.w3.org/2000/svg" width="{WIDTH}" height="{HEIGHT}" '
           f'font-family="sans-serif" font-size="12">',
           f'<rect width="{WIDTH}" height="{HEIGHT}" fill="white"/>',
           f'<text x="{(WIDTH - RIGHT + LEFT) / 2}" y="22" text-anchor="middle" font-size="14">'
           f'Best ob so far against evaluations (same objective, parameters, budget)</text>']
    for decade in range(0, int(x_max) + 1):
        for sub in (1, 2, 5):
            n = sub * 10 ** decade
            if n > budget:
                continue
            x = px(n)
            out.append(f'<line x1="{x:.1f}" y1="{TOP}" x2="{x:.1f}" y2="{HEIGHT - BOTTOM}" '
                       f'stroke="#ddd"/>')
            out.append(f'<text x="{x:.1f}" y="{HEIGHT - BOTTOM + 16}" '
                       f'text-anchor="middle">{n}</text>')
    k = 0
    while y_min + 0.05 * k <= y_max + 1e-9:
        ob = y_min + 0.05 * k
        y = py(ob)
        out.append(f'<line x1="{LEFT}" y1="{y:.1f}" x2="{WIDTH - RIGHT}" y2="{y:.1f}" '
                   f'stroke="#ddd"/>')
        out.append(f'<text x="{LEFT - 6}" y="{y + 4:.1f}" text-anchor="end">{ob:.2f}</text>')
        k += 1
    out.append(f'<text x="{(WIDTH - RIGHT + LEFT) / 2}" y="{HEIGHT - 18}" '
               f'text-anchor="middle">evaluations (log scale)</text>')
    out.append(f'<text x="20" y="{(HEIGHT - BOTTOM + TOP) / 2}" text-anchor="middle" '
               f'transform="rotate(-90 20 {(HEIGHT - BOTTOM + TOP) / 2})">'
               f'best ob so far (baseline = 1)</text>')
    for i, (label, pts) in enumerate(series):
        colour = COLOURS[i % len(COLOURS)]
        path = " ".join(f"{px(n):.1f},{py(ob):.1f}" for n, ob in pts)
        out.append(f'<polyline fill="none" stroke="{colour}" stroke-width="2" points="{path}"/>')
        y = TOP + 30 * i + 10
        out.append(f'<line x1="{WIDTH - RIGHT + 12}" y1="{y}" x2="{WIDTH - RIGHT + 32}" '
                   f'y2="{y}" stroke="{colour}" stroke-width="2"/>')
        words = label.split(" (")
        out.append(f'<text x="{WIDTH - RIGHT + 36}" y="{y + 4}" font-size="10">{words[0]}</text>')
        out.append(f'<text x="{WIDTH - RIGHT + 36}" y="{y + 14}" font-size="9" fill="#555">'
                   f'({words[1]}</text>')
    out.append("</svg>")
    with open(out_path, "w") as fh:
        fh.write("\n".join(out) + "\n")


if __name__ == "__main__":
    main()
