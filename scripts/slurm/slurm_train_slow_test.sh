#!/usr/bin/env bash
# CTest "slurm_train_distributed" (labels slow, slurm): brings up a single-node Slurm
# (local_slurm.sh), builds a small training pack (dnd synth, ingest kapture, pack), submits
# train.sbatch as a 2-task job (srun dnd train --distributed, the rendezvous from Slurm's
# variables) and checks that it ran distributed: both ranks joined one group from Slurm's
# environment, ended with the same weights, and rank 0 wrote the run with world_size 2. Exit 77
# (a skip, with the reason) when Slurm cannot start here.
#   slurm_train_slow_test.sh DND WORK
set -euo pipefail
dnd=$1
work=$2
here=$(cd "$(dirname "$0")" && pwd)
rm -rf "$work"
mkdir -p "$work/logs"
"$here/local_slurm.sh" start "$work/slurm" || exit $?
trap '"$here/local_slurm.sh" stop "$work/slurm"' EXIT
export SLURM_CONF="$work/slurm/slurm.conf"

"$dnd" synth --preset metro --frames 12 --cameras 1 --width 320 --height 240 --seed 4 \
  --out "$work/cap" --quiet --no-ply > /dev/null
"$dnd" ingest kapture --input "$work/cap/kapture" --masks "$work/cap/oracle/kapture/masks" \
  --mask-source oracle --world-up-from "$work/cap/oracle/scene.json" --threads 1 --quiet \
  --out "$work/split" > /dev/null
"$dnd" pack --split "$work/split" --size 128x96 --out "$work/pack" > /dev/null

run="$work/run"
DND="$dnd" sbatch --wait --ntasks 2 --cpus-per-task 1 --output "$work/logs/train-%j.out" \
  "$here/train.sbatch" --pack "$work/pack" --out "$run" --resnet 18 --base-channels 8 \
  --batch 1 --max-steps 4 --epochs 100 --workers 1 --quiet --dist-timeout 60 > "$work/sbatch.out" \
  || { echo "FAIL: the training job failed:" >&2; cat "$work"/logs/train-*.out >&2; exit 1; }
log=$(ls "$work"/logs/train-*.out)
fail() { echo "FAIL: $*; the job's output:" >&2; cat "$log" >&2; exit 1; }
for rank in 0 1; do
  grep -q "^distributed: rank $rank of 2 (local rank $rank, from slurm)" "$log" \
    || fail "rank $rank did not join from Slurm's environment"
  grep -q "^distributed (gloo, rank $rank of 2): max |weight - rank 0's| = 0$" "$log" \
    || fail "rank $rank did not end with rank 0's weights"
done
[ -f "$run/model.pt" ] || fail "rank 0 wrote no model.pt"
/usr/bin/python3 - "$run" <<'PY' || fail "the run's files are not a 2-rank run of 4 steps"
import json, sys
run = sys.argv[1]
config = json.load(open(run + "/config.json"))
assert config["distributed"]["world_size"] == 2, config.get("distributed")
assert config["distributed"]["global_batch"] == 2, config.get("distributed")
assert len(open(run + "/log.csv").read().splitlines()) == 1 + 4
PY
echo "slurm train: $(grep -c '^distributed: rank' "$log") ranks from Slurm in one group, same weights," \
  "$(grep '^trained' "$log")"
