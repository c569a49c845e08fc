#!/usr/bin/env bash
# The Exudyn cross-check's own venv (CI never needs it: its reference output is a fixture).
# Exudyn's eigenvalue solver needs scipy.
set -euo pipefail
cd "$(dirname "$0")"
python3 -m venv .venv
.venv/bin/pip install --quiet "exudyn==1.13.6" numpy scipy
.venv/bin/python -c 'import exudyn, numpy, scipy; print("exudyn", exudyn.__version__, "numpy", numpy.__version__, "scipy", scipy.__version__)'
