#!/usr/bin/env python3
"""Best-so-far ob against evaluations on the vehicle objective: monorail's default against the peers.

Reads `vehicle_peers.json` (written by `vehicle_peers.py`, with monorail's own runs added by its
`--ours`) and writes one SVG: one colour per method (and per handling of infeasible points:
`wall`, 1e3; `penalty`, ob plus the violations), one dash pattern per seed, a logarithmic
evaluation axis from 1 to the budget. A curve starts at its method's first feasible evaluation.
Standard library only, so it runs with any Python 3:

    python3 validation/anneal/plot_vehicle_peers.py validation/anneal/vehicle_peers.json \\
        docs/figures/vehicle_peers.svg
"""

import json
import math
import sys

WIDTH, HEIGHT = 800, 480
LEFT, RIGHT, TOP, BOTTOM = 70, 230, 40, 60
# (method, what it saw of an infeasible point) -> legend name, colour.
METHODS = {
    ("monorail", None): ("monorail default", "#1f77b4"),
    ("dual_annealing", "wall"): ("dual_annealing, wall", "#ff7f0e"),
    ("dual_annealing", "penalty"): ("dual_annealing, penalty", "#d62728"),
    ("cma", "wall"): ("CMA-ES, wall", "#9467bd"),
    ("cma", "penalty"): ("CMA-ES, penalty", "#2ca02c"),
}
DASHES = ["", "6,3", "2,3"]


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
    peers_path, out_path = sys.argv[1:3]
    with open(peers_path) as fh:
        data = json.load(fh)
    budget = data["budget"]
    series = []
    for run in data["runs"]:
        curve = [tuple(p) for p in run["curve"] if math.isfinite(p[1])]
        name, colour = METHODS[(run["method"], run.get("infeasible"))]
        series.append((name, run["seed"], run["best_ob"], colour, steps(curve, budget)))
    # Axes: log10 evaluations from 1 to the budget; ob from just below the best to above the
    # worst first point (capped at 1.5: a higher start is drawn on the top edge, and said so).
    lo = min(ob for *_, pts in series for _, ob in pts)
    hi = max(pts[0][1] for *_, pts in series if pts)
    y_min = math.floor(lo * 50) / 50
    y_max = min(max(1.05, math.ceil(hi * 20) / 20), 1.5)
    clipped = hi > y_max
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
           f'Vehicle objective: best feasible ob so far ({len(data["parameters"])} parameters, '
           f'{budget} evaluations)</text>']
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
    step = 0.05 if y_max - y_min > 0.2 else 0.02
    k = math.ceil(y_min / step - 1e-9)
    while step * k <= y_max + 1e-9:
        ob = step * k
        k += 1
        y = py(ob)
        out.append(f'<line x1="{LEFT}" y1="{y:.1f}" x2="{WIDTH - RIGHT}" y2="{y:.1f}" '
                   f'stroke="#ddd"/>')
        out.append(f'<text x="{LEFT - 6}" y="{y + 4:.1f}" text-anchor="end">{ob:.2f}</text>')
    if y_min < 1.0 < y_max:
        out.append(f'<line x1="{LEFT}" y1="{py(1.0):.1f}" x2="{WIDTH - RIGHT}" '
                   f'y2="{py(1.0):.1f}" stroke="#888" stroke-dasharray="4,4"/>')
        out.append(f'<text x="{LEFT + 4}" y="{py(1.0) - 4:.1f}" '
                   f'font-size="10" fill="#555">baseline vehicle</text>')
    out.append(f'<text x="{(WIDTH - RIGHT + LEFT) / 2}" y="{HEIGHT - 18}" '
               f'text-anchor="middle">vehicle evaluations (log scale; infeasible ones count)'
               f'</text>')
    out.append(f'<text x="18" y="{(HEIGHT - BOTTOM + TOP) / 2}" text-anchor="middle" '
               f'transform="rotate(-90 18 {(HEIGHT - BOTTOM + TOP) / 2})">'
               f'best feasible ob so far (baseline = 1; lower is better)</text>')
    if clipped:
        out.append(f'<text x="{LEFT + 4}" y="{TOP - 4}" font-size="10" fill="#555">'
                   f'starts above {y_max:.2f} are drawn on the top edge</text>')
    for i, (name, seed, best, colour, pts) in enumerate(series):
        path = " ".join(f"{px(n):.1f},{py(ob):.1f}" for n, ob in pts)
        dash = DASHES[seed % len(DASHES)]
        dash_attr = f' stroke-dasharray="{dash}"' if dash else ""
        out.append(f'<polyline fill="none" stroke="{colour}" stroke-width="1.8"{dash_attr} '
                   f'points="{path}"/>')
        y = TOP + 28 * i + 6
        out.append(f'<line x1="{WIDTH - RIGHT + 12}" y1="{y}" x2="{WIDTH - RIGHT + 36}" '
                   f'y2="{y}" stroke="{colour}" stroke-width="1.8"{dash_attr}/>')
        out.append(f'<text x="{WIDTH - RIGHT + 40}" y="{y + 4}" font-size="10">'
                   f'{name}, seed {seed}</text>')
        out.append(f'<text x="{WIDTH - RIGHT + 40}" y="{y + 14}" font-size="9" fill="#555">'
                   f'final ob {best:.4f}</text>')
    out.append("</svg>")
    with open(out_path, "w") as fh:
        fh.write("\n".join(out) + "\n")


if __name__ == "__main__":
    main()
