#!/bin/bash
# Loss-weight grid search of the DnD reference method on a synthetic validation split (the paper
# chose its weights by a small grid search; our default weights are for mean reductions, so
# the paper's do not carry over). A coordinate sweep around the current defaults of `dnd train`
# (read from `dnd train --help`): the default config, then each of lambda_d, lambda_s, lambda_f
# and lambda_n multiplied by 0.1 and by 10 (lambda_p stays 1), 9 runs; variant full, ResNet18,
# seed 0, each run time-limited; every run evaluated with `dnd eval` on the validation split;
# the table, sorted by F+B RMSE, and the best config go to WORK/grid.md.
#
# Data: the train split is cam0 of the protocol's capture (`dnd synth --preset metro --format
# tum --cameras 2 --seed 7`, as model/bench/cpu_ablation.sh makes it, and in the same folders,
# so a WORK shared with the protocol reuses them). The validation split is cam1 of a second
# capture made with --seed 11: other people, other trajectories, never the protocol's test
# split (cam1 of seed 7), so the weights are not tuned on the test set.
#
# Usage: model/bench/grid_search.sh DND_BINARY WORK [MINUTES_PER_RUN]
#   default 10 minutes per run (9 runs: 90 minutes on the 2-core VM).
# Environment: SIZE (default 128x96), RESNET (18), FRAMES (120 per camera), THREADS (2),
#   EPOCHS (20; the time limit usually stops first), SEED (0), VAL_SEED (11),
#   CONFIGS (names of the configs to run, default all 9 in this order: default d0.1 d10 s0.1
#   s10 f0.1 f10 n0.1 n10), MAX_STEPS (also stop every run after this many steps, so that all
#   configs train equally long whatever the machine's load; default: the time limit only).
set -euo pipefail
dnd=$(realpath "${1:?usage: grid_search.sh DND_BINARY WORK [MINUTES_PER_RUN]}")
work=${2:?work folder}
minutes=${3:-10}
size=${SIZE:-128x96}
resnet=${RESNET:-18}
frames=${FRAMES:-120}
threads=${THREADS:-2}
epochs=${EPOCHS:-20}
seed=${SEED:-0}
val_seed=${VAL_SEED:-11}
configs=${CONFIGS:-"default d0.1 d10 s0.1 s10 f0.1 f10 n0.1 n10"}
max_steps=${MAX_STEPS:--1}
here=$(cd "$(dirname "$0")" && pwd)
mkdir -p "$work/logs" "$work/grid/results" "$work/grid/runs" "$work/grid/preds"
log() { echo "[$(date -u +%H:%M:%S)] $*" | tee -a "$work/logs/grid.log"; }
run() { log "$*"; "$@" >>"$work/logs/grid_commands.log" 2>&1 || { log "FAILED: $*"; tail -20 "$work/logs/grid_commands.log"; exit 1; }; }

# The current defaults, from `dnd train --help` ("--w-depth VALUE" then "... [default: 0.1]").
default_of() {
  "$dnd" train --help 2>&1 | awk -v flag="--$1" '$1 == flag { getline; if (match($0, /\[default: [^]]*\]/)) print substr($0, RSTART + 10, RLENGTH - 11); exit }'
}
declare -A base
for flag in w-depth w-photometric w-smoothness w-flow-shape w-normal-scale; do
  base[$flag]=$(default_of "$flag")
  [ -n "${base[$flag]}" ] || { echo "cannot read the default of --$flag from dnd train --help" >&2; exit 1; }
done
reduction=$(default_of loss-reduction)
log "grid: ${minutes} min/run (max steps ${max_steps}), ${size}, ResNet${resnet}, ${frames} frames/camera, seed ${seed}, validation seed ${val_seed}, ${threads} threads"
log "defaults: lambda_d ${base[w-depth]}, lambda_p ${base[w-photometric]}, lambda_s ${base[w-smoothness]}, lambda_f ${base[w-flow-shape]}, lambda_n ${base[w-normal-scale]}, reduction ${reduction}"

# Train split: cam0 of the protocol's capture; validation split: cam1 of the seed-11 capture.
synth() {  # folder seed
  if [ ! -d "$work/$1/tum" ]; then
    run "$dnd" synth --preset metro --format tum --frames "$frames" --cameras 2 --width 256 --height 192 \
        --seed "$2" --no-lidar --no-ply --quiet --threads "$threads" --out "$work/$1"
  fi
}
synth synth 7
synth synth_val "$val_seed"
cam0=$(ls -d "$work"/synth/tum/*cam0 | head -1)
val_cam1=$(ls -d "$work"/synth_val/tum/*cam1 | head -1)
prepare() {  # name sequence synth_folder partition
  local name=$1 seq=$2 capture=$3 part=$4
  if [ ! -f "$work/${name}_split/split.json" ]; then
    run "$dnd" ingest tum --input "$seq" --out "$work/${name}_split" --camera "$seq/calibration.json" \
        --masks "$work/$capture/oracle/tum/$(basename "$seq")/masks" --partition "$part" --overwrite
  fi
  if [ ! -f "$work/${name}_pack/manifest.json" ]; then
    run "$dnd" pack --split "$work/${name}_split" --partition "$part" --size "$size" --quiet \
        --out "$work/${name}_pack"
  fi
}
prepare train "$cam0" synth train
# The validation split plays the test role for `dnd pack --partition test` and `dnd eval`.
prepare val "$val_cam1" synth_val test

# Config name -> weight flags: "default", or <term><factor> with term d|s|f|n, factor 0.1|10.
weights_of() {
  local d=${base[w-depth]} p=${base[w-photometric]} s=${base[w-smoothness]}
  local f=${base[w-flow-shape]} n=${base[w-normal-scale]}
  local scale=${1:1}
  case "$1" in
    default) ;;
    d0.1|d10) d=$(awk -v a="$d" -v b="$scale" 'BEGIN { print a * b }') ;;
    s0.1|s10) s=$(awk -v a="$s" -v b="$scale" 'BEGIN { print a * b }') ;;
    f0.1|f10) f=$(awk -v a="$f" -v b="$scale" 'BEGIN { print a * b }') ;;
    n0.1|n10) n=$(awk -v a="$n" -v b="$scale" 'BEGIN { print a * b }') ;;
    *) echo "unknown config '$1' (default d0.1 d10 s0.1 s10 f0.1 f10 n0.1 n10)" >&2; return 1 ;;
  esac
  echo "--w-depth $d --w-photometric $p --w-smoothness $s --w-flow-shape $f --w-normal-scale $n"
}
for config in $configs; do weights_of "$config" >/dev/null; done  # fail before training

for config in $configs; do
  name="grid-${config}"
  read -r -a flags <<<"$(weights_of "$config")"
  if [ ! -f "$work/grid/runs/$name/model.pt" ]; then
    run "$dnd" train --pack "$work/train_pack" --out "$work/grid/runs/$name" --variant full \
        --seed "$seed" --resnet "$resnet" --epochs "$epochs" --batch 4 --threads "$threads" \
        --loss-reduction "$reduction" "${flags[@]}" --max-minutes "$minutes" --max-steps "$max_steps" --quiet
  fi
  run "$dnd" predict --model "$work/grid/runs/$name" --pack "$work/val_pack" \
      --out "$work/grid/preds/$name" --threads "$threads" --quiet
  run "$dnd" eval --split "$work/val_split" --pred "$work/grid/preds/$name/depth.npy" --name "$name" \
      --threads "$threads" --out "$work/grid/results/$name.json"
done
/usr/bin/python3 "$here/grid_table.py" "$work/grid" $configs >"$work/grid.md.tmp"
mv "$work/grid.md.tmp" "$work/grid.md"
cat "$work/grid.md"
log "done: $work/grid.md"
