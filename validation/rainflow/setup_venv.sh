#!/usr/bin/env bash
# The Python reference of the rainflow counter's fixture, in the validation venv (CI never needs
# it: the fixture it writes is committed).
set -euo pipefail
cd "$(dirname "$0")/.."
python3 -m venv .venv
.venv/bin/pip install --quiet 'rainflow==3.2.0'
.venv/bin/python -c "import rainflow; print('rainflow', rainflow.__version__)"
