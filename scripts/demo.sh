#!/usr/bin/env bash
# The main job: set up (idempotent), then `toolcog demo` — the service stack (sim, perception,
# augmentation, executor over Zenoh) does one tool-use task of paper Sec. 4.6, writes a report
# folder with a Rerun recording, and stops. Arguments go to `toolcog demo` (e.g. a scene file).
set -euo pipefail
cd "$(dirname "$0")/.."
scripts/setup.sh >&2  # stdout is the demo's (--json prints one object there)
source scripts/env.sh
exec .venv/bin/toolcog demo "$@"
