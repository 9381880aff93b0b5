#!/usr/bin/env bash
# Installs SUMO 1.28 from PyPI (the eclipse-sumo wheel) into a folder of its own, for the
# second pass of the SUMO-facing tests, and prints the path of its `sumo` binary: the ELF
# file under sumo/bin/, not the Python wrapper the wheel puts on PATH. Idempotent: an
# installed, working copy is reused. Nothing is installed system-wide.
set -euo pipefail

VERSION=1.28.0
DIR="${SUMO_PYPI_DIR:-$HOME/.cache/traco-sumo/eclipse-sumo-$VERSION}"
BIN="$DIR/sumo/bin/sumo"

say() { printf 'sumo-pypi: %s\n' "$*" >&2; }

if [ -x "$BIN" ] && "$BIN" --version >/dev/null 2>&1; then
  :
else
  # Debian's python3 with pip (python3-pip); --target keeps it out of the system
  # site-packages, which Debian manages (PEP 668).
  PYTHON=/usr/bin/python3
  [ -x "$PYTHON" ] || PYTHON=python3
  if ! "$PYTHON" -m pip --version >/dev/null 2>&1; then
    SUDO=""
    if [ "$(id -u)" -ne 0 ]; then SUDO="sudo"; fi
    say "installing python3-pip"
    export DEBIAN_FRONTEND=noninteractive
    $SUDO apt-get update -qq
    $SUDO apt-get install -y -qq --no-install-recommends python3-pip
  fi
  say "installing eclipse-sumo==$VERSION into $DIR"
  rm -rf "$DIR.partial"
  mkdir -p "$(dirname "$DIR")"
  "$PYTHON" -m pip install --quiet --disable-pip-version-check --no-warn-script-location \
    --root-user-action=ignore --target "$DIR.partial" "eclipse-sumo==$VERSION"
  rm -rf "$DIR"
  mv "$DIR.partial" "$DIR"
fi

# Read all of --version before taking its first line (see setup.sh).
version=$("$BIN" --version 2>/dev/null)
say "found ${version%%$'\n'*} at $BIN"
echo "$BIN"
