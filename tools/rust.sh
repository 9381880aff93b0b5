#!/usr/bin/env bash
# Makes sure a Rust toolchain is on PATH (the machine's rustup one); installs nothing else.
set -euo pipefail
if ! command -v cargo >/dev/null 2>&1; then
  if [ -x "$HOME/.cargo/bin/cargo" ]; then
    echo "setup: cargo is in \$HOME/.cargo/bin; add it to PATH (source \$HOME/.cargo/env)" >&2
  else
    echo "setup: ERROR: no cargo found; install Rust with rustup first" >&2
  fi
  exit 1
fi
echo "setup: $(cargo --version)"
