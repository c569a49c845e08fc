#!/usr/bin/env python3
"""Outside optimisers on the vehicle objective, through `cargo xtask evaluate --stream`.

The same objective `cargo xtask optimise` minimises (same configuration, baseline, track seeds
and constraints), driven as a black box by scipy's dual_annealing and pycma's CMA-ES at the
budget of the quick preset. CI never runs this script; its output is committed as
`vehicle_peers.json` with the versions used.

    bash validation/anneal/setup_venv.sh          # numpy, scipy, cma, pymoo in validation/.venv
    validation/.venv/bin/python validation/anneal/vehicle_peers.py --seeds 0 1 2 > peers.json

(the commands behind the committed `vehicle_peers.json` are in this folder's README).
`--methods cma` (or `dual_annealing`) runs one of them, `--seeds` any subset, so the runs can go
to separate processes; `--merge` joins their outputs and `--ours SEED=CSV` adds monorail's own
runs (the `evaluations.csv` of `optimise --seed SEED`) for the table and figure. `--config` with
`preset = "quick_paper"` compares on the paper's single-run objective (the default is the duty
cycle of the quick preset).

The optimised parameters are the selection of a finished `optimise` run (`--result
out/optimise/result.json`, its `best_x` names), or the paper's 14 when no run is given. Every
evaluation is counted; the best-so-far curve is recorded per run.
"""

import argparse
import csv
import json
import os
import subprocess
import sys
import time

import numpy as np

PAPER_14 = [
    "front.gearbox_bushing.ky", "front.gearbox_bushing.kz", "front.air_spring.ky",
    "front.air_spring.cz", "rear.air_spring.cz", "front.guide_wheel.kr",
    "front.driving_wheel.kr", "front.driving_wheel.cr", "front.driving_wheel.c_alpha",
    "front.stable_wheel.kr", "front.stable_wheel.c_alpha", "rear.driving_wheel.kr",
    "rear.stable_wheel.kr", "rear.stable_wheel.c_alpha",
]


# Weight of the summed relative constraint violations under `--infeasible penalty`.
PENALTY = 1.0


class BudgetExhausted(Exception):
    """Raised instead of an evaluation past the budget, so every method gets the same count."""


class Objective:
    """One `xtask evaluate --stream` process; each call is one vehicle evaluation."""

    def __init__(self, xtask, names, budget, config=None, threads=None, infeasible="wall"):
        cmd = [xtask, "evaluate", "--stream"] + (["--config", config] if config else [])
        cmd += ["--threads", str(threads)] if threads else []
        self.budget = budget
        self.proc = subprocess.Popen(cmd, stdin=subprocess.PIPE, stdout=subprocess.PIPE,
                                     text=True, bufsize=1)
        self.names = names
        self.infeasible = infeasible
        self.n_evaluations = 0
        self.best = float("inf")
        self.curve = []  # (evaluations, best so far)

    def __call__(self, x):
        if self.n_evaluations >= self.budget:
            raise BudgetExhausted
        line = json.dumps({n: float(v) for n, v in zip(self.names, x)})
        self.proc.stdin.write(line + "\n")
        self.proc.stdin.flush()
        answer = json.loads(self.proc.stdout.readline())
        self.n_evaluations += 1
        ob = answer["ob"] if answer["status"] == "ok" else float("inf")
        if ob < self.best:
            self.best = ob
            self.curve.append((self.n_evaluations, ob))
        if np.isfinite(ob):
            return ob
        if (self.infeasible == "penalty" and answer["status"] == "infeasible"
                and answer["ob"] is not None):
            # An exterior penalty: ob plus the summed violations. The vehicle's constraints are
            # relative, (limit - value)/limit; a `[constraints.max_static_deflection_m]` limit,
            # off by default, reports metres and so weighs far less here.
            violation = sum(max(0.0, -m) for m in answer["constraint_margins"].values()
                            if m is not None)
            return answer["ob"] + PENALTY * violation
        return 1e3

    def close(self):
        self.proc.stdin.close()
        self.proc.wait()


def run_dual_annealing(f, lower, upper, seed, budget):
    from scipy.optimize import dual_annealing
    dual_annealing(f, list(zip(lower, upper)), seed=seed, maxfun=budget)


def run_cma(f, lower, upper, seed, budget, sigma0=0.2):
    """pycma's CMA-ES from the baseline (x = 0) with IPOP restarts (population doubled at each
    restart) until the budget is spent, as in `side_by_side.py`."""
    import cma
    x0 = [0.0] * len(lower)
    cma.fmin(f, x0, sigma0, restarts=20, incpopsize=2,
             options={"bounds": [list(lower), list(upper)], "seed": seed + 1,
                      "maxfevals": budget, "verbose": -9, "verb_log": 0, "verb_disp": 0})


def ours_curve(path):
    """Best-so-far (evaluations, ob) of the `annealing` rows of an `optimise` evaluations.csv,
    in evaluation order (infeasible and failed rows count as evaluations), and their number."""
    curve, best, n = [], float("inf"), 0
    with open(path) as fh:
        for row in csv.DictReader(fh):
            if row["stage"] != "annealing":
                continue
            n += 1
            ob = float(row["ob"]) if row["status"] == "ok" else float("inf")
            if ob < best:
                best = ob
                curve.append((n, ob))
    return curve, n


def main():
    parser = argparse.ArgumentParser()
    parser.add_argument("--xtask", default=os.environ.get("XTASK", "target/release/xtask"))
    parser.add_argument("--config", default=None)
    parser.add_argument("--result", default=None, help="result.json of an optimise run")
    parser.add_argument("--budget", type=int, default=3224)
    parser.add_argument("--seeds", type=int, nargs="+", default=[0, 1, 2])
    parser.add_argument("--threads", type=int, default=None,
                        help="worker threads of each evaluate process (results do not depend on it)")
    parser.add_argument("--methods", nargs="*", default=["dual_annealing", "cma"],
                        choices=["dual_annealing", "cma"])
    parser.add_argument("--infeasible", choices=["wall", "penalty"], default="wall",
                        help="what a peer sees of an infeasible point: 1e3 (wall, as a failed "
                             "run) or ob plus the summed relative violations (penalty)")
    parser.add_argument("--merge", nargs="+", default=[], metavar="JSON",
                        help="add the runs of earlier outputs of this script (one per process)")
    parser.add_argument("--ours", nargs="+", default=[], metavar="SEED=CSV",
                        help="add monorail's own runs: the evaluations.csv of `optimise --seed SEED`")
    args = parser.parse_args()
    names = PAPER_14
    if args.result:
        with open(args.result) as fh:
            names = list(json.load(fh)["best_x"].keys())
    lower = [-0.5] * len(names)
    upper = [0.5] * len(names)
    runs = []
    runners = {"dual_annealing": run_dual_annealing, "cma": run_cma}
    for method, runner in [(m, runners[m]) for m in args.methods]:
        for seed in args.seeds:
            f = Objective(args.xtask, names, args.budget, args.config, args.threads,
                          args.infeasible)
            t0 = time.perf_counter()
            try:
                runner(f, lower, upper, seed, args.budget)
            except BudgetExhausted:
                pass
            finally:
                f.close()
            runs.append({"method": method, "seed": seed, "infeasible": args.infeasible,
                         "best_ob": f.best,
                         "evaluations": f.n_evaluations, "wall_s": time.perf_counter() - t0,
                         "curve": f.curve})
            print(f"{method} seed {seed}: ob = {f.best:.4f} after {f.n_evaluations}",
                  file=sys.stderr)
    for path in args.merge:
        with open(path) as fh:
            earlier = json.load(fh)
        if earlier["parameters"] != names or earlier["budget"] != args.budget:
            sys.exit(f"{path}: other parameters or budget than this run")
        # Runs written before `--infeasible` existed saw the wall.
        runs.extend({"infeasible": "wall", **r} if r["method"] != "monorail" else r
                    for r in earlier["runs"])
    for item in args.ours:
        seed, _, path = item.partition("=")
        curve, n = ours_curve(path)
        runs.append({"method": "monorail", "seed": int(seed), "best_ob": curve[-1][1],
                     "evaluations": n, "curve": curve})
    order = {"monorail": 0, "dual_annealing": 1, "cma": 2}
    runs.sort(key=lambda r: (order[r["method"]], r.get("infeasible", ""), r["seed"]))
    import scipy
    import cma
    json.dump({"parameters": names, "budget": args.budget,
               "versions": {"scipy": scipy.__version__, "cma": cma.__version__},
               "runs": runs}, sys.stdout, indent=1)


if __name__ == "__main__":
    main()
