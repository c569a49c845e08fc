#!/bin/bash
# A Slurm batch script for `xtask optimise --backend mpi` (docs/cluster.md): 4 ranks on 2 nodes,
# 4 cores per rank. Rank 0 runs the driver and writes every file; the other ranks only evaluate
# rows. The result is bit-identical to `--backend threads` with the same configuration and seed.
#
# Build once on the cluster (Open MPI or MPICH, plus libclang for the bindings):
#   cargo build -p xtask --release --features mpi
# Submit from the repository root:
#   sbatch examples/slurm/optimise.sbatch
# An interrupted or failed job continues from its checkpoint with any number of ranks:
#   RESUME=1 sbatch examples/slurm/optimise.sbatch
#
#SBATCH --job-name=monorail-optimise
#SBATCH --nodes=2
#SBATCH --ntasks=4
#SBATCH --cpus-per-task=4
#SBATCH --time=02:00:00
#SBATCH --output=monorail-optimise-%j.log

set -euo pipefail

XTASK="${XTASK:-target/release/xtask}"
CONFIG="${CONFIG:-crates/monorail-study/data/optimise.toml}"
OUT="${OUT:-out/optimise-$SLURM_JOB_ID}"
# One rayon thread per core Slurm gave the rank (the default would be every core of the node).
THREADS="${SLURM_CPUS_PER_TASK:-1}"

if [[ -n "${RESUME:-}" ]]; then
    # Give OUT of the interrupted job, e.g. OUT=out/optimise-123456 RESUME=1 sbatch ...
    args=(optimise --resume "$OUT")
else
    args=(optimise --config "$CONFIG" --out "$OUT")
fi

# srun starts the ranks (Slurm's PMI); `mpirun -np "$SLURM_NTASKS"` works as well with Open MPI.
# --quiet: no progress bars in the log, warnings only; the per-level log is kept with RUST_LOG=info.
srun --cpu-bind=cores "$XTASK" "${args[@]}" \
    --backend mpi --threads "$THREADS" --rank-timeout-s 600 --quiet
