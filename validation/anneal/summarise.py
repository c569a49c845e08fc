#!/usr/bin/env python3
"""Set the monorail optimisers against the scipy/pymoo reference runs in reference.json.

    python3 validation/anneal/summarise.py > validation/anneal/monorail.json

For every case and seed of reference.json it runs `cargo xtask anneal` three times — MSSA with
the default preset (its own schedule), MSSA with the default preset fitted to the evaluation
budget dual_annealing used, and the GA with the budget pymoo's GA had — and prints one JSON
object; a Markdown table of the median gaps to the minimum (median evaluations in brackets) goes
to stderr. Set XTASK to
a prebuilt binary (e.g. target/release/xtask) to skip cargo.
"""

import json
import os
import shlex
import statistics
import subprocess
import sys

HERE = os.path.dirname(os.path.abspath(__file__))
XTASK = shlex.split(os.environ.get("XTASK", "cargo xtask"))


def anneal(*args):
    out = subprocess.run(XTASK + ["anneal", *args], check=True, capture_output=True, text=True)
    r = json.loads(out.stdout)
    return {"best": r["best_value"], "evaluations": r["evaluations"], "wall_s": r["wall_s"]}


def main():
    ref = json.load(open(os.path.join(HERE, "reference.json")))
    out = {"source": "validation/anneal/summarise.py", "cases": []}
    rows = []
    for case in ref["cases"]:
        f, dim, m = case["function"], str(case["dim"]), case["minimum"]
        seeds = [r["seed"] for r in case["dual_annealing"]]
        mssa = [anneal("--function", f, "--dim", dim, "--seed", str(s)) for s in seeds]
        budget = str(case["pymoo_ga_budget"])
        mssa_budget = [anneal("--function", f, "--dim", dim, "--seed", str(s), "--budget", budget)
                       for s in seeds]
        ga = [anneal("--function", f, "--dim", dim, "--seed", str(s), "--algorithm", "ga",
                     "--budget", str(case["pymoo_ga_budget"])) for s in seeds]
        out["cases"].append({"function": f, "dim": case["dim"], "mssa_default": mssa,
                             "mssa_default_same_budget": mssa_budget,
                             "ga_same_budget_as_pymoo": ga})
        med = lambda runs, key: statistics.median(r[key] for r in runs)
        gap = lambda runs: statistics.median(r["best"] - m for r in runs)
        rows.append(f"| {f}-{dim} | {gap(case['dual_annealing']):.2e} ({med(case['dual_annealing'], 'evaluations'):.0f}) "
                    f"| {gap(case['pymoo_ga']):.2e} ({case['pymoo_ga_budget']}) "
                    f"| {gap(mssa):.2e} ({med(mssa, 'evaluations'):.0f}) "
                    f"| {gap(mssa_budget):.2e} ({med(mssa_budget, 'evaluations'):.0f}) "
                    f"| {gap(ga):.2e} ({med(ga, 'evaluations'):.0f}) |")
    print("| case | scipy dual_annealing | pymoo GA | MSSA default | MSSA default, same budget "
          "| monorail GA |", file=sys.stderr)
    print("|---|---|---|---|---|---|", file=sys.stderr)
    for row in rows:
        print(row, file=sys.stderr)
    json.dump(out, sys.stdout, indent=1)
    sys.stdout.write("\n")


if __name__ == "__main__":
    main()
