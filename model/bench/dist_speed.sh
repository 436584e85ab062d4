#!/usr/bin/env bash
# Training speed of 1 process x 2 threads against 2 processes x 1 thread (`dnd train
# --distributed`, Gloo on localhost), the same global batch and steps, side by side in one run:
#   model/bench/dist_speed.sh DND PACK [STEPS=20] [RESNET=18] [GLOBAL_BATCH=4] [ROUNDS=2]
# Prints each run's "trained ..." line (images/s over the whole run, the whole group's images).
set -euo pipefail
dnd=$1
pack=$2
steps=${3:-20}
resnet=${4:-18}
batch=${5:-4}
rounds=${6:-2}
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
common=(--pack "$pack" --resnet "$resnet" --max-steps "$steps" --epochs 1000 --quiet --workers 1)
port=$(/usr/bin/python3 -c 'import socket; s=socket.socket(); s.bind(("127.0.0.1", 0)); print(s.getsockname()[1])')
for round in $(seq 1 "$rounds"); do
  line=$(nice -n 19 "$dnd" train "${common[@]}" --out "$work/one_$round" --batch "$batch" \
    --threads 2 | grep '^trained')
  echo "round $round, 1 process x 2 threads, batch $batch: $line"
  for rank in 1 0; do
    RANK=$rank WORLD_SIZE=2 MASTER_ADDR=127.0.0.1 MASTER_PORT=$port nice -n 19 "$dnd" train \
      "${common[@]}" --out "$work/two_$round" --batch $((batch / 2)) --threads 1 --distributed \
      > "$work/rank$rank.log" 2>&1 &
    pids[$rank]=$!
  done
  wait "${pids[0]}" "${pids[1]}"
  echo "round $round, 2 processes x 1 thread, batch $((batch / 2)) each: $(grep '^trained' "$work/rank0.log")"
done
