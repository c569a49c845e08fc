#!/usr/bin/env bash
# Strong scaling of `xtask optimise --backend mpi` on one machine: a fixed small optimise job
# (the quick_paper objective, 12 s runs, a Sobol step of N = 16 over the 34 parameters and 400
# evaluations of the efficient optimiser in batches of 8) run on 1 and 2 ranks × 1 and 2
# threads. Prints the wall time of each, the speed-up and parallel efficiency against 1 rank ×
# 1 thread, and checks that result.json is byte-identical in all four runs (and in the plain
# threaded run). Writes validation/mpi/scaling.csv (or $OUT_CSV).
#
# Run it on an idle machine with at least 4 cores for meaningful efficiencies (on 2 cores the
# 2 × 2 run oversubscribes); a loaded machine measures the other processes.
#
# Usage: validation/mpi/scaling.sh [XTASK_BINARY]
#   default binary: target/release/xtask, built first with
#   cargo build -p xtask --release --features mpi
# SCALING_SAMPLES, SCALING_EVALUATIONS and SCALING_DURATION_S (default 16, 400, 12) shrink the
# job for a quick check of the script itself; the figures are taken with the defaults.
set -euo pipefail
cd "$(dirname "$0")/../.."
root="$(pwd)"

xtask="${1:-${CARGO_TARGET_DIR:-target}/release/xtask}"
if [[ ! -x "$xtask" ]]; then
    echo "scaling: no xtask binary at $xtask; build it with" >&2
    echo "  cargo build -p xtask --release --features mpi" >&2
    exit 1
fi
xtask="$(realpath "$xtask")"
out_csv="${OUT_CSV:-$root/validation/mpi/scaling.csv}"
mpi_flags=(--oversubscribe --bind-to none)
if [[ "$(id -u)" == 0 ]]; then
    mpi_flags+=(--allow-run-as-root)
fi

work="$(mktemp -d)"
# The runs' stderr (warnings, MPI's messages) goes to a log, shown when a run fails.
log="$work/stderr.log"
trap 'status=$?; if [[ $status != 0 ]]; then tail -n 40 "$log" >&2; fi; rm -rf "$work"' EXIT
cd "$work"
cat > job.toml <<TOML
preset = "quick_paper"
seed = 11
[simulation]
duration_s = ${SCALING_DURATION_S:-12.0}
transient_s = 2.0
[selection]
method = "sobol"
samples = ${SCALING_SAMPLES:-16}
top_k = 6
[annealing]
algorithm = "efficient"
batch_size = 8
max_evaluations = ${SCALING_EVALUATIONS:-400}
TOML

# Wall time of a command, s (bash's own clock: no extra process in the timed section).
timed() {
    local start end
    start=$EPOCHREALTIME
    "$@" >/dev/null 2>>"$log"
    end=$EPOCHREALTIME
    awk -v a="$start" -v b="$end" 'BEGIN { printf "%.3f", b - a }'
}
calc() { awk "BEGIN { printf \"%.6f\", $1 }"; }

echo "job: $(tr '\n' ' ' < job.toml)"
echo "load before: $(uptime)"
echo "ranks,threads,wall_s,speedup,efficiency,result_identical" > "$out_csv"
t_threads=$(timed "$xtask" optimise --config job.toml --threads 1 --out threads_1 --quiet)
echo "threads backend, 1 thread: ${t_threads} s"
base=""
for ranks in 1 2; do
    for threads in 1 2; do
        dir="mpi_${ranks}x${threads}"
        t=$(timed mpirun "${mpi_flags[@]}" -np "$ranks" "$xtask" optimise --config job.toml \
            --backend mpi --threads "$threads" --out "$dir" --quiet)
        [[ -z "$base" ]] && base="$t"
        cores=$((ranks * threads))
        speedup=$(calc "$base / $t")
        efficiency=$(calc "$speedup / $cores")
        if cmp -s threads_1/result.json "$dir/result.json"; then same=yes; else same=no; fi
        printf '%d,%d,%.2f,%.3f,%.3f,%s\n' "$ranks" "$threads" "$t" "$speedup" "$efficiency" \
            "$same" >> "$out_csv"
        printf '%d rank(s) x %d thread(s): %7.2f s  speed-up %.2f  efficiency %3.0f %%  result.json identical: %s\n' \
            "$ranks" "$threads" "$t" "$speedup" "$(calc "100 * $efficiency")" "$same"
    done
done
echo "load after: $(uptime)"
echo "written: $out_csv"
if grep -q ',no$' "$out_csv"; then
    echo "scaling: result.json differs between runs" >&2
    exit 1
fi
