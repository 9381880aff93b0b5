# Sourced by tools/lane_queue.sh and tools/extend_queue.sh after they set B (the binary), R (the
# runs folder) and Q (its jobs file): checks both, and defines run_env (`env -u
# OPENBLAS_CORETYPE` unless KEEP_CORETYPE=1) and log (a timestamped line in R/queue.log).
[ -x "$B" ] || { echo "no binary $B" >&2; exit 1; }
[ -f "$Q" ] || { echo "no jobs file $Q" >&2; exit 1; }
run_env() { if [ "${KEEP_CORETYPE:-0}" = 1 ]; then "$@"; else env -u OPENBLAS_CORETYPE "$@"; fi; }
log() { echo "$(date +%H:%M:%S) $*" >> "$R/queue.log"; }
