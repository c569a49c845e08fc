#!/usr/bin/env python3
"""Reference runs of scipy's dual_annealing and pymoo's GA on the monorail-anneal test functions.

Independent optimisers on the same functions and boxes as `monorail_anneal::TestFunction`, to set
the Rust MSSA and GA results (`cargo xtask anneal ...`) against. CI never runs this script.

    pip install numpy scipy pymoo
    python3 validation/anneal/compare_scipy_pymoo.py > validation/anneal/reference.json

For every (function, dimension) it runs seeds 0..4 of
  - scipy.optimize.dual_annealing (defaults: local search on, maxfun as given), and
  - pymoo GA (pop_size 100, SBX eta 15 p 0.9, PM eta 20, binary tournament; pymoo defaults)
    with the same evaluation budget as dual_annealing used,
and prints one JSON object: final best values, evaluations and wall time per run.
Eq. (50) uses [-5, 5]^34 (x_{2.7} of the paper read as x_27); its minimum there is -849.0980013673708.
"""

import json
import math
import sys
import time

import numpy as np
from scipy.optimize import dual_annealing


def rastrigin(x):
    return 10.0 * len(x) + float(np.sum(x * x - 10.0 * np.cos(2.0 * math.pi * x)))


def ackley(x):
    n = len(x)
    return (-20.0 * math.exp(-0.2 * math.sqrt(float(np.sum(x * x)) / n))
            - math.exp(float(np.sum(np.cos(2.0 * math.pi * x))) / n) + 20.0 + math.e)


def eq50(v):
    x = lambda i: v[i - 1]
    s = x(33) + x(34)
    return (x(1) * math.sin(x(34)) + x(2) * math.cos(x(33)) + x(3) * math.cos(s) - x(4)
            + x(5) ** 3 * math.sin(s) + x(6) - x(7) ** 2 + math.sin(x(9)) + math.cos(x(10))
            + math.sin(x(11) + x(12)) - math.cos(x(13) + x(14))
            + x(15) * math.sin(x(16) - x(17)) + x(18) * math.sin(x(19) + x(20)) ** 2
            - x(21) * math.cos(x(22) + x(23)) + x(24) * math.cos(x(25) - x(26)) ** 2
            + x(27) ** 4 - x(28) * x(29) * x(30) * x(31) + 5.0 * x(32) + x(8))


CASES = [
    ("rastrigin", rastrigin, 10, 5.12, 0.0),
    ("ackley", ackley, 10, 32.768, 0.0),
    ("rastrigin", rastrigin, 30, 5.12, 0.0),
    ("eq50", eq50, 34, 5.0, -849.0980013673708),
]
SEEDS = range(5)


def run_dual_annealing(f, dim, half_width, seed):
    bounds = [(-half_width, half_width)] * dim
    t0 = time.perf_counter()
    res = dual_annealing(f, bounds, seed=seed)
    return {"seed": seed, "best": float(res.fun), "evaluations": int(res.nfev),
            "wall_s": time.perf_counter() - t0}


def run_pymoo_ga(f, dim, half_width, seed, budget):
    try:
        from pymoo.algorithms.soo.nonconvex.ga import GA
        from pymoo.core.problem import ElementwiseProblem
        from pymoo.optimize import minimize
    except ImportError:
        return None

    class P(ElementwiseProblem):
        def __init__(self):
            super().__init__(n_var=dim, n_obj=1, xl=-half_width, xu=half_width)

        def _evaluate(self, x, out, *args, **kwargs):
            out["F"] = f(x)

    t0 = time.perf_counter()
    res = minimize(P(), GA(pop_size=100), ("n_evals", budget), seed=seed, verbose=False)
    return {"seed": seed, "best": float(res.F[0]), "evaluations": int(res.algorithm.evaluator.n_eval),
            "wall_s": time.perf_counter() - t0}


def main():
    out = {"source": "validation/anneal/compare_scipy_pymoo.py",
           "versions": {"numpy": np.__version__}, "cases": []}
    import scipy
    out["versions"]["scipy"] = scipy.__version__
    try:
        import pymoo
        out["versions"]["pymoo"] = pymoo.__version__
    except ImportError:
        out["versions"]["pymoo"] = None
    for name, f, dim, half_width, minimum in CASES:
        da = [run_dual_annealing(f, dim, half_width, s) for s in SEEDS]
        budget = int(np.median([r["evaluations"] for r in da]))
        ga = [run_pymoo_ga(f, dim, half_width, s, budget) for s in SEEDS]
        out["cases"].append({"function": name, "dim": dim, "box": [-half_width, half_width],
                             "minimum": minimum, "dual_annealing": da,
                             "pymoo_ga_budget": budget,
                             "pymoo_ga": [r for r in ga if r is not None]})
        print(f"{name}-{dim}: dual_annealing {[round(r['best'] - minimum, 6) for r in da]}, "
              f"GA {[round(r['best'] - minimum, 6) for r in ga if r]}", file=sys.stderr)
    json.dump(out, sys.stdout, indent=1)
    sys.stdout.write("\n")


if __name__ == "__main__":
    main()
