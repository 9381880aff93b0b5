#!/usr/bin/env bash
# Installs, from Debian only, the system packages traco-sumo needs. Idempotent: it installs only
# what is missing and runs `apt-get update` only when it has something to install.
set -euo pipefail

PACKAGES=(sumo sumo-tools libtorch-dev libopenblas0-pthread xvfb x11-utils python3 pkg-config libfontconfig1-dev)

say() { printf 'setup: %s\n' "$*"; }

missing=()
for pkg in "${PACKAGES[@]}"; do
  if dpkg-query -W -f='${Status}' "$pkg" 2>/dev/null | grep -q 'install ok installed'; then
    :
  else
    missing+=("$pkg")
  fi
done

if [ ${#missing[@]} -eq 0 ]; then
  say "all packages present: ${PACKAGES[*]}"
else
  SUDO=""
  if [ "$(id -u)" -ne 0 ]; then SUDO="sudo"; fi
  say "installing: ${missing[*]}"
  export DEBIAN_FRONTEND=noninteractive
  $SUDO apt-get update -qq
  $SUDO apt-get install -y -qq --no-install-recommends "${missing[@]}"
  say "installed: ${missing[*]}"
fi

# Read the whole output before taking its first line: `| head -n 1` could close the pipe
# early, and under pipefail sumo's SIGPIPE would look like a failure.
if ! version=$(sumo --version 2>/dev/null); then
  say "ERROR: 'sumo --version' failed after installation" >&2
  exit 1
fi
say "found ${version%%$'\n'*}"
if [ ! -e /usr/lib/x86_64-linux-gnu/libtorch.so ] && [ ! -e /usr/lib/libtorch.so ] && ! ls /usr/lib/*/libtorch.so >/dev/null 2>&1; then
  say "ERROR: libtorch.so not found under /usr/lib after installing libtorch-dev" >&2
  exit 1
fi
say "libtorch found (LIBTORCH=/usr)"
