#!/usr/bin/env bash
# Re-resolve constraints.txt: the newest versions that pyproject.toml's ranges allow, kept only if
# the whole suite passes with them (docs/install.md, "Versions").
#   1. a throwaway venv gets toolcog[full,test,dev] with no constraints; its `pip freeze`
#      (toolcog itself left out) is the new pin list;
#   2. a second one gets toolcog[perception,opencv-ppf,test] under that list, and adds the
#      packages only it has (opencv-contrib-python-headless);
#   3. .venv and .venv-opencv are rebuilt from the new file and scripts/test.sh runs; if it
#      fails, the old constraints.txt is put back (and the environments rebuilt from it).
# Usage: scripts/refresh-constraints.sh     (then commit constraints.txt if it changed)
set -euo pipefail
cd "$(dirname "$0")/.."
py="${PYTHON:-python3}"
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT

freeze() { "$1/bin/python" -m pip freeze --exclude-editable | grep -viE '^toolcog([=@ ]|$)'; }
name_of() { sed -E 's/[=<>!~ @].*//' | tr 'A-Z_.' 'a-z--'; }

"$py" -m venv "$work/full"
"$work/full/bin/python" -m pip install -q --upgrade pip
"$work/full/bin/python" -m pip install -q -e ".[full,test,dev]"
freeze "$work/full" >"$work/full.txt"

"$py" -m venv "$work/opencv"
"$work/opencv/bin/python" -m pip install -q --upgrade pip
"$work/opencv/bin/python" -m pip install -q -c "$work/full.txt" -e ".[perception,opencv-ppf,test]"
freeze "$work/opencv" >"$work/opencv.txt"

name_of <"$work/full.txt" | sort -u >"$work/full.names"
{
  sed -n '1,/^$/p' constraints.txt | grep '^#' | grep -v '^# Python '
  echo "# Python $("$py" -c 'import platform; print(platform.python_version())'), $(date -u +%Y-%m-%d)."
  echo
  cat "$work/full.txt"
  while read -r line; do
    if ! grep -qx "$(echo "$line" | name_of)" "$work/full.names"; then echo "$line"; fi
  done <"$work/opencv.txt"
} >"$work/constraints.txt"

cp constraints.txt "$work/constraints.old"
cp "$work/constraints.txt" constraints.txt
if scripts/test.sh; then
  echo "refresh-constraints: suite passed; constraints.txt updated:"
  diff "$work/constraints.old" constraints.txt || true
else
  echo "refresh-constraints: the suite failed on the new versions; constraints.txt kept as it was" >&2
  cp "$work/constraints.old" constraints.txt
  touch constraints.txt
  scripts/setup.sh
  exit 1
fi
