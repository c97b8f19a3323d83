#!/usr/bin/env bash
# The main job for now: set up (idempotent), then run the planar experiment of paper Sec. 4.5.
set -euo pipefail
cd "$(dirname "$0")/.."
scripts/setup.sh
source scripts/env.sh
exec .venv/bin/toolcog planar-experiment "$@"
