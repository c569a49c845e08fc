"""Reference rainflow counts for monorail-metrics' counter (ASTM E1049-85 §5.4.4).

Counts every sequence with the independent `rainflow` package (PyPI, pinned in setup_venv.sh)
and writes crates/monorail-metrics/tests/fixtures/rainflow_reference.json, which the crate's
tests compare cycle by cycle (range, mean, count, start and end index). The sequences are exact
in binary and in JSON (integers and multiples of 1/8), so the comparison is exact.

    validation/rainflow/setup_venv.sh && validation/.venv/bin/python validation/rainflow/make_reference.py
"""
import json
import pathlib
import random

import rainflow

OUT = (pathlib.Path(__file__).resolve().parents[2]
       / "crates/monorail-metrics/tests/fixtures/rainflow_reference.json")


def cases():
    # ASTM E1049-85 Fig. 6 (the standard's worked example of §5.4.4).
    yield "astm_e1049_fig6", [-2, 1, -3, 5, -1, 3, -4, 4, -2]
    # Plateaus, repeated reversals, a monotone ramp, a constant record.
    yield "plateaus", [0, 0, 3, 3, 3, -1, -1, 2, 2, 5, 5, 0, 0]
    yield "ramp", list(range(10))
    yield "constant", [7] * 12
    yield "three_points", [1, 4, 2]
    rng = random.Random(20261218)
    for k in range(24):
        n = rng.choice([3, 4, 5, 10, 57, 200, 1000])
        yield f"random_int_{k}", [rng.randint(-50, 50) for _ in range(n)]
    for k in range(12):
        n = rng.choice([20, 300, 1500])
        # A random walk in steps of 1/8: long, nested cycles and frequent plateaus.
        x, series = 0.0, []
        for _ in range(n):
            x += rng.randint(-16, 16) / 8.0
            series.append(x)
        yield f"random_walk_{k}", series


def main():
    out = []
    for name, series in cases():
        cycles = [list(c) for c in rainflow.extract_cycles(series)]
        out.append({"name": name, "series": series, "cycles": cycles})
    payload = {
        "generator": "validation/rainflow/make_reference.py",
        "reference": f"rainflow {rainflow.__version__} (PyPI), extract_cycles",
        "cycle_fields": ["range", "mean", "count", "start_idx", "end_idx"],
        "cases": out,
    }
    OUT.parent.mkdir(parents=True, exist_ok=True)
    OUT.write_text(json.dumps(payload, separators=(",", ":")) + "\n")
    print(f"{len(out)} cases -> {OUT}")


if __name__ == "__main__":
    main()
