#!/usr/bin/env bash
# Idempotent set-up for a fresh machine: system packages, .venv, toolcog installed editable.
# Usage: scripts/setup.sh            (runtime + test/dev extras)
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

install_python() {
  local py="${PYTHON:-python3}"
  [ -x .venv/bin/python ] || "$py" -m venv .venv
  local stamp=.venv/.toolcog-installed
  if [ ! -f "$stamp" ] || [ pyproject.toml -nt "$stamp" ]; then
    .venv/bin/python -m pip install -q --upgrade pip
    .venv/bin/python -m pip install -q -e ".[test,dev]"
    touch "$stamp"
  fi
}

install_system_packages
install_python
echo "setup: ready (.venv)"
