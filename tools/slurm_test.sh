#!/usr/bin/env bash
# The SLURM test, for real: starts a single-node SLURM cluster on this machine (munged,
# slurmctld and slurmd, their sockets and ports on loopback, every file in a temporary
# folder), submits a 2-cell tiny grid with `traco-sumo experiment submit --slurm`, waits
# for the array job, checks that both cells finished through SLURM and that
# `experiment report` reports them, and stops every daemon it started (also on failure).
#
#   bash tools/slurm_test.sh            # installs slurm-wlm and munge (Debian) if missing
#   BIN=target/release/traco-sumo bash tools/slurm_test.sh
#
# Exit 0 and a last line "slurm test: 1 passed, 0 failed" when it worked.
set -euo pipefail
cd "$(dirname "$0")/.."
REPO=$(pwd)
BIN=${BIN:-target/debug/traco-sumo}
TIMEOUT=${SLURM_TEST_TIMEOUT:-600}

say() { echo "slurm test: $*"; }
fail() {
    say "FAILED: $*"
    for f in "$D"/*.log "$D"/exp/slurm/*.out "$D"/exp/logs/*.log; do
        [ -f "$f" ] && { echo "--- $f"; tail -n 30 "$f"; }
    done
    say "0 passed, 1 failed"
    exit 1
}

if ! command -v slurmctld >/dev/null || ! command -v munged >/dev/null; then
    say "installing slurm-wlm and munge"
    export DEBIAN_FRONTEND=noninteractive
    apt-get update -qq
    apt-get install -y -qq --no-install-recommends slurm-wlm munge >/dev/null
fi
if [ ! -x "$BIN" ]; then
    say "building $BIN"
    if [[ "$BIN" == *release* ]]; then cargo build --release --quiet; else cargo build --quiet; fi
fi
BIN=$(realpath "$BIN")

D=$(mktemp -d /tmp/traco-slurm.XXXXXX)
chmod 700 "$D"
JOBS=()
stop() {
    # Only what this script started: its jobs first (so no job step outlives slurmd), then
    # the daemons by the pids they recorded.
    if [ ${#JOBS[@]} -gt 0 ] && [ -n "${SLURM_CONF:-}" ]; then
        scancel "${JOBS[@]}" 2>/dev/null || true
        for _ in $(seq 60); do
            squeue -h -j "$(IFS=,; echo "${JOBS[*]}")" 2>/dev/null | grep -q . || break
            sleep 0.5
        done
    fi
    for name in slurmd slurmctld munged; do
        if [ -f "$D/$name.pid" ]; then
            pid=$(cat "$D/$name.pid")
            if kill -0 "$pid" 2>/dev/null; then
                kill "$pid" 2>/dev/null || true
                for _ in $(seq 50); do kill -0 "$pid" 2>/dev/null || break; sleep 0.1; done
                kill -9 "$pid" 2>/dev/null || true
            fi
        fi
    done
    if [ -n "${KEEP_SLURM_TEST_DIR:-}" ]; then say "files kept in $D"; else rm -rf "$D"; fi
}
trap stop EXIT

HOST=$(hostname -s)
# Ports unlikely to clash with a real cluster's (6817/6818) on a shared machine.
CTLD_PORT=${SLURMCTLD_PORT:-16817}
SLURMD_PORT=${SLURMD_PORT:-16818}

# munge: a fresh key and a private socket.
head -c 1024 /dev/urandom >"$D/munge.key"
chmod 400 "$D/munge.key"
munged --force --key-file="$D/munge.key" --socket="$D/munge.socket" \
    --pid-file="$D/munged.pid" --log-file="$D/munged.log" --seed-file="$D/munged.seed" \
    || fail "munged did not start (see $D/munged.log)"

mkdir -p "$D/state" "$D/spool"
cat >"$D/slurm.conf" <<EOF
ClusterName=tracotest
SlurmctldHost=$HOST(127.0.0.1)
SlurmctldPort=$CTLD_PORT
SlurmdPort=$SLURMD_PORT
SlurmUser=root
SlurmdUser=root
AuthType=auth/munge
CredType=cred/munge
AuthInfo=socket=$D/munge.socket
StateSaveLocation=$D/state
SlurmdSpoolDir=$D/spool
SlurmctldPidFile=$D/slurmctld.pid
SlurmdPidFile=$D/slurmd.pid
SlurmctldLogFile=$D/slurmctld.log
SlurmdLogFile=$D/slurmd.log
ProctrackType=proctrack/linuxproc
TaskPlugin=task/none
JobAcctGatherType=jobacct_gather/none
AccountingStorageType=accounting_storage/none
SchedulerType=sched/builtin
SelectType=select/cons_tres
SelectTypeParameters=CR_Core
ReturnToService=2
MpiDefault=none
SlurmctldTimeout=30
SlurmdTimeout=30
NodeName=$HOST NodeAddr=127.0.0.1 CPUs=$(nproc) State=UNKNOWN
PartitionName=tiny Nodes=$HOST Default=YES MaxTime=INFINITE State=UP
EOF
export SLURM_CONF="$D/slurm.conf"

slurmctld -f "$SLURM_CONF" -i || fail "slurmctld did not start"
slurmd -f "$SLURM_CONF" || fail "slurmd did not start"
for _ in $(seq 60); do
    state=$(sinfo -h -N -o '%T' 2>/dev/null | head -n1 || true)
    [ "$state" = idle ] && break
    sleep 1
done
[ "${state:-}" = idle ] || fail "the node never became idle (sinfo: ${state:-nothing})"
say "single-node cluster up: $(sinfo -h -o '%P %D %T %C')"

# The 2-cell grid: IPPO on the intersection, seeds 0 and 1, tiny budgets.
cat >"$D/grid.toml" <<EOF
name = "slurm-tiny"
steps = 40
seeds = [0, 1]
algorithms = ["ippo"]

[eval]
episodes = 1

[overrides.run]
checkpoint_every = 1
plot_every = 100

[overrides.env]
agents = 4
horizon = 30
# 40 training steps must end an episode (the report draws learning curves from ended
# episodes): the episode ends at the short horizon, as in the other tiny test configs.
end_at_horizon = true

[overrides.learn.ppo]
train_batch = 48
batch_unit = "agent-steps"
minibatch = 24
epochs = 1

[overrides.learn.network]
hidden = [8, 8]

[[scenario]]
net = "$REPO/sumo_nets/intersection.net.xml"
EOF

cd "$D"
out=$("$BIN" experiment submit grid.toml --slurm --partition tiny --cpus-per-task 1 --out exp) \
    || fail "experiment submit failed: $out"
echo "$out"
job=$(echo "$out" | sed -n 's/^submitted job \([0-9]*\).*/\1/p')
[ -n "$job" ] || fail "no job id in: $out"
JOBS+=("$job")
grep -q -- '--array=0-1$' exp/slurm/cells-1.sbatch || fail "the script is not a 2-task array"
grep -qF -- 'experiment cell exp --id "${cells[$SLURM_ARRAY_TASK_ID]}"' exp/slurm/cells-1.sbatch \
    || fail "the tasks do not run the per-cell entry point"

start=$(date +%s)
while squeue -h -j "$job" 2>/dev/null | grep -q .; do
    [ $(( $(date +%s) - start )) -lt "$TIMEOUT" ] || fail "job $job still queued after ${TIMEOUT}s"
    sleep 2
done
say "job $job left the queue after $(( $(date +%s) - start ))s"

"$BIN" experiment status exp | tee "$D/status.txt"
grep -q 'cells: 2 done, 0 running, 0 left of 2' "$D/status.txt" || fail "not every cell is done"
for seed in 0 1; do
    run=exp/runs/intersection-ippo-s$seed
    for f in config.toml progress.csv checkpoints/last.ckpt eval-last-s1000000.json; do
        [ -f "$run/$f" ] || fail "$run/$f is missing"
    done
    # The cell ran inside a SLURM task: its array task's output names it.
done
grep -l 'cell intersection-ippo-s0: done' exp/slurm/"${job}"_*.out >/dev/null \
    || fail "no SLURM task output says it ran cell s0"
grep -l 'cell intersection-ippo-s1: done' exp/slurm/"${job}"_*.out >/dev/null \
    || fail "no SLURM task output says it ran cell s1"

# A resubmission finds nothing left to do.
again=$("$BIN" experiment submit grid.toml --slurm --out exp)
echo "$again" | grep -q 'no cell left to submit' || fail "resubmission was not a no-op: $again"

"$BIN" experiment report exp
grep -q '| ippo | 2/2 | last |' exp/report/report.md || fail "the report has no 2-seed IPPO row"
[ -f exp/report/learning-intersection.png ] || fail "no learning curves"
say "report: $(grep -c '' exp/report/report.md) lines, $(ls exp/report | wc -l) files"
say "1 passed, 0 failed"
