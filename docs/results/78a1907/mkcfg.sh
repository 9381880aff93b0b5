#!/usr/bin/env bash
# mkcfg.sh NAME HIDDEN OVERLAP -> NAME.toml from configs/intersection.toml
set -e
name=$1; hidden=$2; overlap=$3
sed -e "s/^hidden = \[256, 256\]/hidden = $hidden/" -e "s/^torch_threads = 1/torch_threads = 1\noverlap = $overlap/" \
  /work/main/configs/intersection.toml > /work/main/runs/w/$name.toml
