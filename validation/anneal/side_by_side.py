#!/usr/bin/env python3
"""Every optimiser at the same evaluation budget: the monorail default, MSSA and the GA against
scipy's dual_annealing and pycma's CMA-ES, on Rastrigin-30, Ackley-30 and the paper's Eq. (50).

    bash validation/anneal/setup_venv.sh      # numpy, scipy, cma, pymoo in validation/.venv
    cargo build --release -p xtask
    XTASK=target/release/xtask validation/.venv/bin/python validation/anneal/side_by_side.py \
        > validation/anneal/side_by_side.json
    python3 validation/anneal/side_by_side.py --plot validation/anneal/side_by_side.json \
        docs/figures/optimisers_side_by_side.svg

For each case and seeds 0–9 it runs, every one with the same budget (68 000 evaluations on the
30-D functions, 71 000 on Eq. (50), the figures scipy's `dual_annealing` needs with its own
defaults there):
  - `cargo xtask anneal --algorithm efficient` (the default optimiser of `optimise`),
    `--algorithm mssa` (the MSSA default preset fitted to the budget) and `--algorithm ga`,
    each with `--trace` for its best-so-far curve;
  - scipy's `dual_annealing` (defaults, `maxfun` = budget);
  - pycma's CMA-ES with IPOP restarts (`cma.fmin`, σ₀ = 0.3 of the box width, x₀ uniform in
    the box from the seed, population doubled at each restart).
A counting wrapper stops the Python optimisers at the budget exactly (an evaluation past it
raises), so every method is judged on the same number of function values. Prints one JSON object
(final best, evaluations to the target from the full curve, and the best-so-far curve per
run at 20 points per decade) and a Markdown table on
stderr. `--plot JSON SVG` draws the median gap to the minimum against evaluations, one panel per
case (standard library only). CI never runs this script; its JSON output is committed.
"""

import argparse
import json
import math
import os
import shlex
import statistics
import subprocess
import sys
import tempfile
import time

HERE = os.path.dirname(os.path.abspath(__file__))
sys.path.insert(0, HERE)

# (name, dim, half width of the box, minimum, target gap, budget)
CASES = [
    ("rastrigin", 30, 5.12, 0.0, 1e-2, 68_000),
    ("ackley", 30, 32.768, 0.0, 1e-2, 68_000),
    ("eq50", 34, 5.0, -849.0980013673708, 1e-2, 71_000),
]
SEEDS = range(10)
METHODS = ["efficient", "mssa", "ga", "dual_annealing", "cma"]
LABELS = {
    "efficient": "monorail default (efficient)",
    "mssa": "MSSA (default preset, fitted)",
    "ga": "monorail GA",
    "dual_annealing": "scipy dual_annealing",
    "cma": "pycma IPOP-CMA-ES",
}


class BudgetExhausted(Exception):
    """Raised instead of an evaluation past the budget."""


class Counted:
    """f with an evaluation count, a budget and the best-so-far curve."""

    def __init__(self, f, budget):
        self.f, self.budget, self.n, self.best, self.curve = f, budget, 0, math.inf, []

    def __call__(self, x):
        if self.n >= self.budget:
            raise BudgetExhausted
        import numpy as np
        value = float(self.f(np.asarray(x, dtype=float)))
        self.n += 1
        if value < self.best:
            self.best = value
            self.curve.append((self.n, value))
        return value


def run_xtask(xtask, algorithm, name, dim, seed, budget):
    with tempfile.TemporaryDirectory() as tmp:
        trace = os.path.join(tmp, "trace.csv")
        cmd = xtask + ["anneal", "--function", name, "--dim", str(dim), "--seed", str(seed),
                       "--algorithm", algorithm, "--budget", str(budget), "--trace", trace]
        out = json.loads(subprocess.run(cmd, check=True, capture_output=True, text=True).stdout)
        with open(trace) as fh:
            next(fh)
            curve = [(int(n), float(v)) for n, v in (line.split(",") for line in fh)]
    return out["best_value"], out["evaluations"], out["wall_s"], curve


def run_python(method, f, dim, half_width, seed, budget):
    import numpy as np
    counted = Counted(f, budget)
    t0 = time.perf_counter()
    try:
        if method == "dual_annealing":
            from scipy.optimize import dual_annealing
            dual_annealing(counted, [(-half_width, half_width)] * dim, seed=seed, maxfun=budget)
        else:
            import cma
            rng = np.random.default_rng(seed)
            x0 = rng.uniform(-half_width, half_width, dim)
            cma.fmin(counted, x0, 0.3 * 2.0 * half_width, restarts=20, incpopsize=2,
                     options={"bounds": [-half_width, half_width], "seed": seed + 1,
                              "maxfevals": budget, "verbose": -9, "verb_log": 0,
                              "verb_disp": 0})
    except BudgetExhausted:
        pass
    return counted.best, counted.n, time.perf_counter() - t0, counted.curve


def thin(curve, budget):
    """The best-so-far curve at 20 points per decade of evaluations: for each grid point the
    last improvement at or before it (what the median curves read), plus the final one."""
    grid = sorted({int(round(10 ** (e / 20))) for e in range(0, 200) if 10 ** (e / 20) <= budget})
    kept, i = [], 0
    for g in grid:
        while i + 1 < len(curve) and curve[i + 1][0] <= g:
            i += 1
        if curve and curve[i][0] <= g and (not kept or kept[-1] != curve[i]):
            kept.append(curve[i])
    if curve and (not kept or kept[-1] != curve[-1]):
        kept.append(curve[-1])
    return kept


def evaluations_to(curve, threshold):
    return next((n for n, v in curve if v <= threshold), None)


def measure(args):
    from compare_scipy_pymoo import ackley, eq50, rastrigin
    functions = {"rastrigin": rastrigin, "ackley": ackley, "eq50": eq50}
    xtask = shlex.split(os.environ.get("XTASK", "cargo xtask"))
    out = {"source": "validation/anneal/side_by_side.py", "cases": []}
    for name, dim, half_width, minimum, target, budget in CASES:
        case = {"function": name, "dim": dim, "minimum": minimum, "target_gap": target,
                "budget": budget, "runs": {m: [] for m in args.methods}}
        for method in args.methods:
            for seed in SEEDS:
                if method in ("efficient", "mssa", "ga"):
                    best, n, wall, curve = run_xtask(xtask, method, name, dim, seed, budget)
                else:
                    best, n, wall, curve = run_python(method, functions[name], dim, half_width,
                                                      seed, budget)
                case["runs"][method].append({
                    "seed": seed, "best": best, "evaluations": n, "wall_s": wall,
                    "evaluations_to_target": evaluations_to(curve, minimum + target),
                    "curve": thin(curve, budget)})
                print(f"{name}-{dim} {method} seed {seed}: gap {best - minimum:.3e} "
                      f"({n} evaluations)", file=sys.stderr)
        out["cases"].append(case)
    import cma
    import scipy
    out["versions"] = {"scipy": scipy.__version__, "cma": cma.__version__}
    json.dump(out, sys.stdout, indent=None)
    print(file=sys.stdout)
    print(table(out), file=sys.stderr)


def table(data):
    rows = ["| case (budget) | method | median final gap | worst final gap | seeds at target "
            "| median evaluations to target |", "|---|---|---|---|---|---|"]
    for case in data["cases"]:
        for method, runs in case["runs"].items():
            gaps = [r["best"] - case["minimum"] for r in runs]
            hits = [r["evaluations_to_target"] for r in runs if r["evaluations_to_target"]]
            to_target = f"{statistics.median(hits):,.0f}" if len(hits) == len(runs) else (
                f"{statistics.median(hits):,.0f} (of those reaching it)" if hits else "—")
            rows.append(f"| {case['function']}-{case['dim']} ({case['budget']:,}) "
                        f"| {LABELS[method]} | {statistics.median(gaps):.2e} | {max(gaps):.2e} "
                        f"| {len(hits)}/{len(runs)} | {to_target} |")
    return "\n".join(rows)


def median_curve(runs, minimum, grid):
    """Median over runs of the best-so-far gap at each grid point (∞ before a first value).
    The grid is the one `thin` keeps, so thinned curves give the same medians as full ones."""
    medians = []
    for g in grid:
        values = []
        for r in runs:
            best = math.inf
            for n, v in r["curve"]:
                if n > g:
                    break
                best = v
            values.append(best - minimum)
        medians.append(statistics.median(values))
    return medians


def plot(json_path, svg_path):
    data = json.load(open(json_path))
    colours = {"efficient": "#d62728", "mssa": "#ff7f0e", "ga": "#8c564b",
               "dual_annealing": "#1f77b4", "cma": "#2ca02c"}
    panel_w, panel_h, margin = 360, 280, 60
    n = len(data["cases"])
    width, height = n * (panel_w + margin) + margin, panel_h + 2 * margin + 90
    floor, top = 1e-12, 1e3
    svg = [f'<svg xmlns="http://www.w3.org/2000/svg" width="{width}" height="{height}" '
           f'font-family="sans-serif" font-size="11">',
           f'<rect width="{width}" height="{height}" fill="white"/>']
    for k, case in enumerate(data["cases"]):
        x0, y0 = margin + k * (panel_w + margin), margin
        budget = case["budget"]
        grid = sorted({int(round(10 ** (e / 20))) for e in range(0, 200)
                       if 10 ** (e / 20) <= budget} | {budget})
        lx = lambda e: x0 + panel_w * math.log10(e) / math.log10(budget)
        ly = lambda g: y0 + panel_h * (math.log10(top) - math.log10(min(max(g, floor), top))) / (
            math.log10(top) - math.log10(floor))
        svg.append(f'<rect x="{x0}" y="{y0}" width="{panel_w}" height="{panel_h}" '
                   f'fill="none" stroke="#444"/>')
        svg.append(f'<text x="{x0 + panel_w / 2}" y="{y0 - 10}" text-anchor="middle" '
                   f'font-size="13">{case["function"]}-{case["dim"]}: median gap to the minimum '
                   f'(10 seeds)</text>')
        for e in range(0, int(math.log10(budget)) + 1):
            svg.append(f'<line x1="{lx(10 ** e)}" y1="{y0 + panel_h}" x2="{lx(10 ** e)}" '
                       f'y2="{y0 + panel_h + 4}" stroke="#444"/><text x="{lx(10 ** e)}" '
                       f'y="{y0 + panel_h + 16}" text-anchor="middle">1e{e}</text>')
        for e in range(-12, 4, 3):
            svg.append(f'<line x1="{x0 - 4}" y1="{ly(10 ** e)}" x2="{x0 + panel_w}" '
                       f'y2="{ly(10 ** e)}" stroke="#ddd"/><text x="{x0 - 6}" y="{ly(10 ** e) + 4}" '
                       f'text-anchor="end">1e{e}</text>')
        target = case["target_gap"]
        svg.append(f'<line x1="{x0}" y1="{ly(target)}" x2="{x0 + panel_w}" y2="{ly(target)}" '
                   f'stroke="#999" stroke-dasharray="4 3"/>')
        svg.append(f'<text x="{x0 + panel_w / 2}" y="{y0 + panel_h + 32}" text-anchor="middle">'
                   f'evaluations (budget {budget:,}; dashed: target gap {target:g}; gaps below '
                   f'{floor:g} drawn at it)</text>')
        for method, runs in case["runs"].items():
            med = median_curve(runs, case["minimum"], grid)
            points = " ".join(f"{lx(g):.1f},{ly(m):.1f}" for g, m in zip(grid, med)
                              if math.isfinite(m))
            svg.append(f'<polyline points="{points}" fill="none" stroke="{colours[method]}" '
                       f'stroke-width="1.6"/>')
    for i, method in enumerate(METHODS):
        x, y = margin + i * 230, height - 30
        svg.append(f'<line x1="{x}" y1="{y}" x2="{x + 24}" y2="{y}" stroke="{colours[method]}" '
                   f'stroke-width="2"/><text x="{x + 30}" y="{y + 4}">{LABELS[method]}</text>')
    svg.append("</svg>")
    tmp = svg_path + ".tmp"
    with open(tmp, "w") as fh:
        fh.write("\n".join(svg) + "\n")
    os.replace(tmp, svg_path)
    print(table(data))


def main():
    parser = argparse.ArgumentParser()
    parser.add_argument("--plot", nargs=2, metavar=("JSON", "SVG"))
    parser.add_argument("--methods", nargs="+", default=METHODS, choices=METHODS)
    args = parser.parse_args()
    if args.plot:
        plot(*args.plot)
    else:
        measure(args)


if __name__ == "__main__":
    main()
