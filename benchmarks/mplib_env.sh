#!/usr/bin/env bash
# mplib 0.2.1 (the planner of ManiSkill) in its own venv: it pins numpy 1.26, which the main
# venv (numpy 2) cannot take. Used by `benchmarks/motion.py --section planning`.
set -euo pipefail
cd "$(dirname "$0")/.."
if [ ! -x .venv-mplib/bin/python ]; then
  python3 -m venv .venv-mplib
fi
.venv-mplib/bin/pip install -q "mplib==0.2.1"
.venv-mplib/bin/python -c "import mplib; print('mplib', mplib.__version__, 'in .venv-mplib')"
