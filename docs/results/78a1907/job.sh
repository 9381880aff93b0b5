#!/usr/bin/env bash
# job.sh NAME SEED STEPS ALGO: train runs/w/NAME-sSEED with runs/w/NAME.toml, then eval last ckpt
set -u
name=$1; seed=$2; steps=$3; algo=$4
bin=/work/bin/traco-sumo
dir=/work/main/runs/w/$name-s$seed
cd /work/main
if [ -e $dir/checkpoints/last.ckpt ]; then
  $bin train --resume $dir --steps $steps > $dir.log 2>&1
else
  $bin train --config runs/w/$name.toml --algo $algo --seed $seed --steps $steps --out $dir > $dir.log 2>&1
fi
$bin eval --run $dir --episodes 10 --seed 1000000 >> $dir.log 2>&1
echo "done $name s$seed $(date -u +%H:%M)" >> /work/main/runs/w/done.txt
