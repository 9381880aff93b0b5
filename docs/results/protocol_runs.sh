# Sourced by the scripts that re-evaluate the keyhole net's 300k protocol runs: protocol_run
# LEARNER SEED prints the run folder of that learner's seed (ippo, traco-dret, traco-nocaf;
# seeds 0-4), as the protocol's tables place them (docs/results/protocol.py, protocol_300k).
protocol_run() {
  case $1-$2 in
    ippo-[012]) echo runs/int-oldend/ippo-s$2;; ippo-3) echo runs/int-dret/ippo-s3;;
    traco-dret-[0-3]) echo runs/int-dret/traco-dret-s$2;;
    traco-nocaf-[0-3]) echo runs/int-oldend/traco-nocaf-s$2;;
    *-4) echo runs/int-seed4/$1-s4;;
    *) echo "no protocol run for $1 seed $2" >&2; return 1;;
  esac
}
