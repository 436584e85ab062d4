#!/bin/bash
# The CPU ablation protocol of the DnD reference method on a synthetic metro split:
# variants full, no-fsc-nsc and ph-only, 2 seeds each, every run time-limited, plus the
# classical baselines; every prediction evaluated with `dnd eval` and compared with
# `dnd compare` (bootstrap intervals); the table goes to WORK/table.md.
#
# Usage: model/bench/cpu_ablation.sh DND_BINARY WORK [MINUTES_PER_RUN] [SIZE] [RESNET] [FRAMES]
#   defaults: a 10-minute safety cap per run, 128x96, ResNet18, 120 frames per camera. cam0 of
#   the rig is the train split, cam1 the test split.
# Environment: THREADS (default 2), EPOCHS (default 20), MAX_STEPS (default 600: the budget that
#   decides, so that a busy machine does not change the result; 600 steps took 6-8.5 minutes on
#   the 2-core VM, so 6 runs fit the 60 minutes of training), SEEDS (default "0 1"), VARIANTS
#   (default "full no-fsc-nsc ph-only"), SYNTH_SEED (default 7: the capture), LR (default: the
#   trainer's --lr), TRAIN_FLAGS (more `dnd train` flags, e.g. "--fsc-gradient before-warp"),
#   PRETRAIN_SEED (a capture seed to pretrain on first, never 20-49; default none: no
#   pretraining), PRETRAIN_FRAMES (default 480: frames of that capture's cam0, all train),
#   PRETRAIN_STEPS (default 1200). With pretraining, each run `pre-<name>` trains on the other
#   capture from scratch with the run's seed and the run `<name>` starts from its weights
#   (`dnd train --init-weights`); both count in the training budget.
set -euo pipefail
dnd=$(realpath "${1:?usage: cpu_ablation.sh DND_BINARY WORK [MINUTES] [SIZE] [RESNET] [FRAMES]}")
work=${2:?work folder}
minutes=${3:-10}
size=${4:-128x96}
resnet=${5:-18}
frames=${6:-120}
threads=${THREADS:-2}
epochs=${EPOCHS:-20}
max_steps=${MAX_STEPS:-600}
seeds=${SEEDS:-"0 1"}
variants=${VARIANTS:-"full no-fsc-nsc ph-only"}
synth_seed=${SYNTH_SEED:-7}
lr_flags=()
[ -n "${LR:-}" ] && lr_flags=(--lr "$LR")
read -r -a train_flags <<<"${TRAIN_FLAGS:-}"
pretrain_seed=${PRETRAIN_SEED:-}
pretrain_frames=${PRETRAIN_FRAMES:-480}
pretrain_steps=${PRETRAIN_STEPS:-1200}
if [ -n "$pretrain_seed" ] && [ "$pretrain_seed" -ge 20 ] && [ "$pretrain_seed" -le 49 ]; then
  echo "cpu_ablation.sh: PRETRAIN_SEED $pretrain_seed: capture seeds 20-49 are held out for evaluation" >&2
  exit 1
fi
here=$(cd "$(dirname "$0")" && pwd)
mkdir -p "$work/logs" "$work/results"
log() { echo "[$(date -u +%H:%M:%S)] $*" | tee -a "$work/logs/protocol.log"; }
run() { log "$*"; "$@" >>"$work/logs/commands.log" 2>&1 || { log "FAILED: $*"; tail -20 "$work/logs/commands.log"; exit 1; }; }

log "protocol: ${max_steps} steps/run (cap ${minutes} min), ${size}, ResNet${resnet}, ${frames} frames/camera, capture seed ${synth_seed}, seeds ${seeds}, ${threads} threads, lr ${LR:-default}, train flags '${TRAIN_FLAGS:-}', pretraining ${pretrain_seed:+capture ${pretrain_seed} (${pretrain_frames} frames, ${pretrain_steps} steps)}${pretrain_seed:-none}"
if [ ! -d "$work/synth/tum" ]; then
  run "$dnd" synth --preset metro --format tum --frames "$frames" --cameras 2 --width 256 --height 192 \
      --seed "$synth_seed" --no-lidar --no-ply --quiet --threads "$threads" --out "$work/synth"
fi
cam0=$(ls -d "$work"/synth/tum/*cam0 | head -1)
cam1=$(ls -d "$work"/synth/tum/*cam1 | head -1)
for pair in "train:$cam0" "test:$cam1"; do
  part=${pair%%:*}
  seq=${pair#*:}
  name=$(basename "$seq")
  if [ ! -f "$work/${part}_split/split.json" ]; then
    run "$dnd" ingest tum --input "$seq" --out "$work/${part}_split" --camera "$seq/calibration.json" \
        --masks "$work/synth/oracle/tum/$name/masks" --partition "$part" --overwrite
  fi
  if [ ! -f "$work/${part}_pack/manifest.json" ]; then
    run "$dnd" pack --split "$work/${part}_split" --partition "$part" --size "$size" --quiet \
        --out "$work/${part}_pack"
  fi
done

if [ -n "$pretrain_seed" ] && [ ! -f "$work/pretrain_pack/manifest.json" ]; then
  # Another capture (another scene and crowd) for pretraining: its cam0, every frame a train frame.
  run "$dnd" synth --preset metro --format tum --frames "$pretrain_frames" --cameras 1 --width 256 \
      --height 192 --seed "$pretrain_seed" --no-lidar --no-ply --quiet --threads "$threads" \
      --out "$work/pretrain_synth"
  seq=$(ls -d "$work"/pretrain_synth/tum/*cam0 | head -1)
  run "$dnd" ingest tum --input "$seq" --out "$work/pretrain_split" --camera "$seq/calibration.json" \
      --masks "$work/pretrain_synth/oracle/tum/$(basename "$seq")/masks" --partition train --overwrite
  run "$dnd" pack --split "$work/pretrain_split" --partition train --size "$size" --quiet \
      --out "$work/pretrain_pack"
fi

evaluate() {  # name prediction
  run "$dnd" eval --split "$work/test_split" --pred "$2" --name "$1" --threads "$threads" \
      --out "$work/results/$1.json"
}
for variant in $variants; do
  for seed in $seeds; do
    name="dnd-${variant}-s${seed}"
    init_flags=()
    if [ -n "$pretrain_seed" ]; then
      if [ ! -f "$work/runs/pre-$name/model.pt" ]; then
        run "$dnd" train --pack "$work/pretrain_pack" --out "$work/runs/pre-$name" --variant "$variant" \
            --seed "$seed" --resnet "$resnet" --batch 4 --threads "$threads" \
            --epochs $(( (pretrain_steps * 4 + pretrain_frames - 1) / pretrain_frames )) \
            --max-steps "$pretrain_steps" --max-minutes "$minutes" --quiet ${lr_flags[@]+"${lr_flags[@]}"} \
            ${train_flags[@]+"${train_flags[@]}"}
      fi
      init_flags=(--init-weights "$work/runs/pre-$name")
    fi
    if [ ! -f "$work/runs/$name/model.pt" ]; then
      run "$dnd" train --pack "$work/train_pack" --out "$work/runs/$name" --variant "$variant" \
          --seed "$seed" --resnet "$resnet" --epochs "$epochs" --batch 4 --threads "$threads" \
          --max-steps "$max_steps" --max-minutes "$minutes" --quiet ${lr_flags[@]+"${lr_flags[@]}"} \
          ${train_flags[@]+"${train_flags[@]}"} ${init_flags[@]+"${init_flags[@]}"}
    fi
    run "$dnd" predict --model "$work/runs/$name" --pack "$work/test_pack" --out "$work/preds/$name" \
        --threads "$threads" --quiet
    evaluate "$name" "$work/preds/$name/depth.npy"
  done
done
# The baselines this build has, from `dnd baseline --help` ("--method a|b|c").
methods=$("$dnd" baseline --help 2>&1 | sed -n 's/^ *--method \([a-z_|]*\).*/\1/p' | tr '|' ' ')
[ -n "$methods" ] || { log "FAILED: no baseline methods in '$dnd baseline --help'"; exit 1; }
for method in $methods; do
  run "$dnd" baseline --method "$method" --split "$work/test_split" --out "$work/baselines/$method" \
      --threads "$threads"
  evaluate "baseline-$method" "$work/baselines/$method"
done
# Paired comparisons (bootstrap over test images): every other result against full of each seed.
mkdir -p "$work/compare"
for reference in "$work"/results/dnd-full-s*.json; do
  [ -f "$reference" ] || continue
  ref=$(basename "$reference" .json)
  for result in "$work"/results/*.json; do
    other=$(basename "$result" .json)
    [ "$other" = "$ref" ] && continue
    "$dnd" compare "$result" "$reference" --out "$work/compare/$other-vs-$ref.json" \
        >>"$work/compare/compare.txt" 2>&1 || log "compare $other vs $ref failed"
  done
done
/usr/bin/python3 "$here/ablation_table.py" "$work" | tee "$work/table.md"
log "done: $work/table.md"
