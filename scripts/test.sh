#!/usr/bin/env bash
# The project's test command: set up (idempotent), then lint, type-check and run the suite.
set -euo pipefail
cd "$(dirname "$0")/.."
scripts/setup.sh
source scripts/env.sh
# Tests must not depend on templates a user learned before: give them an empty cache.
TOOLCOG_CACHE="$(mktemp -d)"
export TOOLCOG_CACHE
trap 'rm -rf "$TOOLCOG_CACHE"' EXIT
.venv/bin/ruff check .
.venv/bin/ruff format --check .
.venv/bin/mypy
.venv/bin/python -m pytest -q "$@"
