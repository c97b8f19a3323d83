#!/usr/bin/env bash
# Idempotent set-up for a fresh machine: system packages and two virtual environments, each with
# toolcog installed editable at the versions of constraints.txt (the ones CI passed with):
#   .venv         toolcog[full,test,dev]: everything, what the README's commands and the tests use
#   .venv-opencv  toolcog[perception,opencv-ppf,test]: OpenCV's PPF peer for
#                 benchmarks/perception_ppf.py. Its opencv-contrib-python-headless and SAPIEN's
#                 opencv-python both install `cv2`, so they never share an environment.
# Usage: scripts/setup.sh
# TOOLCOG_CONSTRAINTS=FILE uses another constraints file; empty, none (the newest versions that
# pyproject.toml allows: scripts/refresh-constraints.sh). docs/install.md has the details.
set -euo pipefail
cd "$(dirname "$0")/.."

SUDO=""
if [ "$(id -u)" -ne 0 ]; then SUDO="sudo"; fi

have_pkg() { dpkg-query -W -f='${Status}' "$1" 2>/dev/null | grep -q "install ok installed"; }

mesa_ok() {
  # lavapipe must be >= 24.3 (VK_KHR_external_semaphore_fd), see docs/install.md
  local v
  v=$(dpkg-query -W -f='${Version}' mesa-vulkan-drivers 2>/dev/null || true)
  [ -n "$v" ] && dpkg --compare-versions "$v" ge 24.3
}

install_system_packages() {
  command -v apt-get >/dev/null || { echo "setup: no apt-get; install libusb-1.0-0 libgl1 libgomp1 libvulkan1 and Mesa >= 24.3 by hand" >&2; return; }
  local need=()
  for p in libusb-1.0-0 libgl1 libgomp1 libegl1 libvulkan1 git; do have_pkg "$p" || need+=("$p"); done
  if [ ${#need[@]} -eq 0 ] && mesa_ok; then return; fi
  local codename
  codename=$(. /etc/os-release && echo "${VERSION_CODENAME:-}")
  if [ "$codename" = "bookworm" ] && ! mesa_ok; then
    if ! grep -rqs "bookworm-backports" /etc/apt/sources.list /etc/apt/sources.list.d/; then
      cat <<SRC | $SUDO tee /etc/apt/sources.list.d/bookworm-backports.sources >/dev/null
Types: deb
URIs: http://deb.debian.org/debian
Suites: bookworm-backports
Components: main
Signed-By: /usr/share/keyrings/debian-archive-keyring.gpg
SRC
    fi
  fi
  export DEBIAN_FRONTEND=noninteractive
  $SUDO apt-get update -qq
  $SUDO apt-get install -y -qq --no-install-recommends "${need[@]}" libvulkan1 >/dev/null
  if ! mesa_ok; then
    if [ "$codename" = "bookworm" ]; then
      $SUDO apt-get install -y -qq --no-install-recommends -t bookworm-backports mesa-vulkan-drivers >/dev/null
    else
      $SUDO apt-get install -y -qq --no-install-recommends mesa-vulkan-drivers >/dev/null
    fi
  fi
}

CONSTRAINTS="${TOOLCOG_CONSTRAINTS-constraints.txt}"

opencv_dists() {
  "$1/bin/python" -m pip list --format=freeze 2>/dev/null | grep -iE '^opencv-' | cut -d= -f1 || true
}

install_venv() {  # install_venv DIR EXTRAS: DIR holds toolcog[EXTRAS] at the constrained versions
  local dir="$1" extras="$2" py="${PYTHON:-python3}"
  [ -x "$dir/bin/python" ] || "$py" -m venv "$dir"
  local pip=("$dir/bin/python" -m pip)
  local args=(-q)
  if [ -n "$CONSTRAINTS" ]; then args+=(-c "$CONSTRAINTS"); fi
  local stamp="$dir/.toolcog-installed" want="$extras ${CONSTRAINTS:-unconstrained}"
  # Two OpenCV distributions overwrite each other's cv2 (an older set-up put two in .venv):
  # remove them all, and the install below brings back the one that the extras name.
  local dists
  dists=$(opencv_dists "$dir")
  if [ "$(printf '%s\n' "$dists" | grep -c .)" -gt 1 ]; then
    echo "setup: $dir holds $(echo "$dists" | tr '\n' ' ')(one cv2 between them); reinstalling one" >&2
    # shellcheck disable=SC2086
    "${pip[@]}" uninstall -y -q $dists
    rm -f "$stamp"
  fi
  if [ ! -f "$stamp" ] || [ pyproject.toml -nt "$stamp" ] || [ "$(cat "$stamp")" != "$want" ] ||
    { [ -n "$CONSTRAINTS" ] && [ "$CONSTRAINTS" -nt "$stamp" ]; }; then
    # pip's build back-end writes pages of deprecation warnings even with -q: keep them in a
    # log and show its end only when the install fails.
    local log="$dir/setup-pip.log"
    if ! { "${pip[@]}" install -q --upgrade pip && "${pip[@]}" install "${args[@]}" -e ".[$extras]"; } >"$log" 2>&1; then
      tail -n 40 "$log" >&2
      echo "setup: installing toolcog[$extras] into $dir failed (whole log: $log)" >&2
      exit 1
    fi
    echo "$want" >"$stamp"
  fi
  dists=$(opencv_dists "$dir")
  if [ "$(printf '%s\n' "$dists" | grep -c .)" -gt 1 ]; then
    echo "setup: $dir ended with more than one OpenCV distribution: $dists" >&2
    exit 1
  fi
}

install_python() {
  install_venv .venv "full,test,dev"
  install_venv .venv-opencv "perception,opencv-ppf,test"
}

install_system_packages
install_python
echo "setup: ready (.venv, .venv-opencv)"
