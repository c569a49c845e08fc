#!/usr/bin/env bash
# The Exudyn cross-check from a fresh clone: venv, export, Exudyn model, report.
#   bash validation/exudyn/run.sh [OUT_DIR]      (default out/exudyn)
# Writes OUT_DIR/model.json (the export), OUT_DIR/modes.json and OUT_DIR/report.md; exits 1
# if a car-body mode misses the tolerance (0.5 % frequency, 2 % damping ratio).
# To refresh the fixture the Rust test reads: cp OUT_DIR/modes.json fixtures/exudyn/modes.json
set -euo pipefail
here="$(cd "$(dirname "$0")" && pwd)"
root="$(cd "$here/../.." && pwd)"
out="${1:-$root/out/exudyn}"
[ -x "$here/.venv/bin/python" ] || bash "$here/setup_venv.sh"
cd "$root"
cargo xtask export --out "$out" --quiet
"$here/.venv/bin/python" "$here/run.py" "$out/model.json" "$out"
