#!/usr/bin/env bash
# End-to-end check of `--backend mpi` under a real MPI job (Open MPI's mpirun, 2 ranks): a
# small optimise job (Sobol step and optimiser), `sensitivity --vehicle`, `evaluate` and
# `calibrate` must write byte for byte the files of the same jobs run on threads; a run
# stopped on 2 ranks must resume on 1 rank to the same result; bad input on rank 0 must end
# every rank (exit code 2), not hang; a hung worker must be named with its evaluation, the job
# aborted, and the checkpoint left must resume to the same result. Needs an xtask built with
# `--features mpi`. About a minute on 2 cores.
#
# Usage: .ci/mpi_e2e.sh [XTASK_BINARY]   (default: $CARGO_TARGET_DIR or target, debug/xtask)
set -euo pipefail
cd "$(dirname "$0")/.."
repo="$(pwd)"

xtask="${1:-${CARGO_TARGET_DIR:-target}/debug/xtask}"
xtask="$(realpath "$xtask")"
if [[ ! -x "$xtask" ]]; then
    echo "mpi_e2e: no xtask binary at $xtask (build it with --features mpi)" >&2
    exit 1
fi
command -v mpirun >/dev/null || { echo "mpi_e2e: mpirun not found" >&2; exit 1; }

# Open MPI refuses root unless told; --oversubscribe: 2 ranks even on a 1-core machine.
mpi_flags=(--oversubscribe)
if [[ "$(id -u)" == 0 ]]; then
    mpi_flags+=(--allow-run-as-root)
fi
mpirun_2() { timeout 300 mpirun "${mpi_flags[@]}" -np 2 "$xtask" "$@"; }
mpirun_1() { timeout 300 mpirun "${mpi_flags[@]}" -np 1 "$xtask" "$@"; }

work="$(mktemp -d)"
# The commands' stderr (warnings of the tiny Sobol step, MPI's messages) goes to a log, shown
# when a step fails.
log="$work/stderr.log"
trap 'status=$?; if [[ $status != 0 ]]; then tail -n 60 "$log" >&2; fi; rm -rf "$work"' EXIT
cd "$work"

# A small job: 7 s runs, a Sobol step of N = 4 over the catalogue (4 × 36 rows, checkpointed
# every 64, top 2 kept) and 60 evaluations of the efficient optimiser in batches of 4 (2 per
# rank), about 13 iterations.
cat > tiny.toml <<'TOML'
preset = "quick_paper"
seed = 7
[simulation]
duration_s = 7.0
transient_s = 2.0
[selection]
method = "sobol"
samples = 4
top_k = 2
resamples = 20
[annealing]
algorithm = "efficient"
batch_size = 4
max_evaluations = 60
[objective]
holdout_seeds = []
TOML

same() { # same FILE_A FILE_B WHAT
    if cmp -s "$1" "$2"; then
        echo "   identical: $3"
    else
        echo "mpi_e2e: $3 differs between $1 and $2:" >&2
        diff <(head -c 4000 "$1") <(head -c 4000 "$2") >&2 || true
        exit 1
    fi
}

SECONDS=0
echo "-- optimise: 2 threads"
"$xtask" optimise --config tiny.toml --threads 2 --out threads --quiet >/dev/null 2>>"$log"
echo "-- optimise: mpirun -np 2, 1 thread per rank ($((SECONDS))s)"
mpirun_2 optimise --config tiny.toml --backend mpi --threads 1 --out mpi --quiet >/dev/null 2>>"$log"
for f in result.json evaluations.csv history.csv pareto.csv best_vehicle.toml; do
    same threads/$f mpi/$f "optimise $f"
done

echo "-- optimise: stopped after 2 iterations on 2 ranks, resumed on 1 rank ($((SECONDS))s)"
mpirun_2 optimise --config tiny.toml --backend mpi --threads 1 --out split --quiet \
    --stop-after-levels 2 >/dev/null 2>>"$log"
[[ -f split/checkpoint/meta.json && ! -f split/result.json ]] \
    || { echo "mpi_e2e: the stopped run left no checkpoint" >&2; exit 1; }
mpirun_1 optimise --resume split --backend mpi --threads 2 --quiet >/dev/null 2>>"$log"
same threads/result.json split/result.json "resumed optimise result.json"
same threads/evaluations.csv split/evaluations.csv "resumed optimise evaluations.csv"

echo "-- sensitivity --vehicle: threads vs mpirun -np 2 ($((SECONDS))s)"
"$xtask" sensitivity --vehicle --config tiny.toml --samples 4 --threads 2 --out s_threads \
    --quiet >/dev/null 2>>"$log"
mpirun_2 sensitivity --vehicle --config tiny.toml --samples 4 --backend mpi --threads 1 \
    --out s_mpi --quiet >/dev/null 2>>"$log"
for f in summary.json indices.csv evaluations.csv selection.toml; do
    same s_threads/$f s_mpi/$f "sensitivity $f"
done

echo "-- evaluate: threads vs mpirun -np 2 ($((SECONDS))s)"
cat > vectors.jsonl <<'JSONL'
{"front.air_spring.cz": 0.2}
{"front.air_spring.cz": -0.3, "rear.guide_wheel.kr": 0.4}
{}
{"rear.air_spring.ky": 0.5, "front.stable_wheel.kr": -0.2}
{"front.air_spring.kz": -0.4}
JSONL
"$xtask" evaluate --config tiny.toml --input vectors.jsonl --threads 2 --out e_threads.jsonl 2>>"$log"
mpirun_2 evaluate --config tiny.toml --input vectors.jsonl --backend mpi --threads 1 \
    --out e_mpi.jsonl 2>>"$log"
same e_threads.jsonl e_mpi.jsonl "evaluate output"

echo "-- calibrate: threads vs mpirun -np 2 ($((SECONDS))s)"
calibrate=(calibrate --measurements "$repo/fixtures/measurements.csv" --duration-s 7 --budget 16
    --starts 4 --quiet)
"$xtask" "${calibrate[@]}" --threads 2 --out c_threads >/dev/null 2>>"$log"
mpirun_2 "${calibrate[@]}" --backend mpi --threads 1 --out c_mpi >/dev/null 2>>"$log"
for f in fit.csv calibrated_vehicle.toml; do
    same c_threads/$f c_mpi/$f "calibrate $f"
done
# calibration.json also records the threads and the wall time.
grep -v '"threads"\|"wall_time_s"' c_threads/calibration.json > c_threads.json
grep -v '"threads"\|"wall_time_s"' c_mpi/calibration.json > c_mpi.json
same c_threads.json c_mpi.json "calibrate calibration.json (but threads and wall time)"

echo "-- bad input under mpirun: every rank ends, exit code 2 ($((SECONDS))s)"
set +e
mpirun_2 optimise --config no_such_file.toml --backend mpi --out bad --quiet 2>bad.err
code=$?
set -e
if [[ $code != 2 ]]; then
    echo "mpi_e2e: bad input gave exit code $code, expected 2:" >&2
    cat bad.err >&2
    exit 1
fi
grep -q "no_such_file.toml" bad.err || { echo "mpi_e2e: error does not name the file" >&2; cat bad.err >&2; exit 1; }
echo "   exit code 2, file named"
echo "-- a hung worker: named, the job aborted, its checkpoint resumed on threads ($((SECONDS))s)"
# Rank 1 is stopped (SIGSTOP) once the run has checkpointed; rank 0 must give up on it after
# --rank-timeout-s, name it and the evaluation, abort the MPI job and leave the checkpoint.
set +e
mpirun_2 optimise --config tiny.toml --backend mpi --threads 1 --out hung --quiet \
    --rank-timeout-s 5 >/dev/null 2>hung.err &
job=$!
set -e
worker=""
for _ in $(seq 600); do
    if [[ -f hung/checkpoint/meta.json ]]; then
        for pid in $(pgrep -f "$xtask optimise --config tiny.toml --backend mpi" || true); do
            if tr '\0' '\n' < "/proc/$pid/environ" 2>/dev/null \
                | grep -qx 'OMPI_COMM_WORLD_RANK=1'; then
                worker=$pid
            fi
        done
        [[ -n "$worker" ]] && break
    fi
    sleep 0.1
done
[[ -n "$worker" ]] || { echo "mpi_e2e: rank 1 of the run not found" >&2; exit 1; }
kill -STOP "$worker"
set +e
wait "$job"
code=$?
set -e
kill -CONT "$worker" 2>/dev/null || true
cat hung.err >> "$log"
if [[ $code == 0 ]] || ! grep -q "rank 1 failed at evaluation [0-9]*: no answer" hung.err \
    || ! grep -q "MPI_ABORT" hung.err; then
    echo "mpi_e2e: the hung worker was not reported and aborted (exit code $code):" >&2
    cat hung.err >&2
    exit 1
fi
echo "   exit code $code: $(grep -o 'rank 1 failed at evaluation [0-9]*' hung.err | head -n 1)"
[[ -f hung/checkpoint/meta.json && ! -f hung/result.json ]] \
    || { echo "mpi_e2e: the aborted run left no checkpoint" >&2; exit 1; }
"$xtask" optimise --resume hung --threads 2 --quiet >/dev/null 2>>"$log"
same threads/result.json hung/result.json "optimise result.json resumed after the abort"
same threads/evaluations.csv hung/evaluations.csv "evaluations.csv resumed after the abort"

echo "mpi_e2e: all identical (${SECONDS}s)"
