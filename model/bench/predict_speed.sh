#!/bin/bash
# Inference speed of the DnD network at three sizes, in one run, against the same network in
# PyTorch Python: for each size, `dnd predict --predict-size WxH --upsampling bilinear` over a
# test pack (the whole command's per-image time: batch assembly, resize, network, bilinear
# resampling to the split's size; bilinear because a network size above the split's cannot go
# through the guided upsampler),
# `dnd train --speed-test` (the C++ network alone on random input, batch 1) and
# model/bench/speed.py (the PyTorch network alone, batch 1), interleaved round by round so that
# machine load hits all three alike.
#
# Usage: model/bench/predict_speed.sh DND_BINARY RUN TEST_PACK WORK [THREADS] [ROUNDS] [RUNS]
#   RUN is a `dnd train` run folder (its config.json gives the ResNet depth), TEST_PACK a
#   `dnd pack --partition test` folder; defaults: 2 threads, 2 rounds, 9 timed network runs per
#   size for the network-only rows. Sizes: SIZES (default "128x96 320x256 640x480").
# Writes WORK/predict_speed.md (a table of medians over rounds) and WORK/raw.tsv.
set -euo pipefail
dnd=$(realpath "${1:?usage: predict_speed.sh DND_BINARY RUN TEST_PACK WORK [THREADS] [ROUNDS] [RUNS]}")
run=${2:?run folder}
pack=${3:?test pack}
work=${4:?work folder}
threads=${5:-2}
rounds=${6:-2}
runs=${7:-9}
sizes=${SIZES:-"128x96 320x256 640x480"}
here=$(cd "$(dirname "$0")" && pwd)
resnet=$(/usr/bin/python3 -c "import json,sys; print(json.load(open(sys.argv[1]))['network']['resnet_layers'])" \
  "$run/config.json")
mkdir -p "$work"
raw="$work/raw.tsv"
printf "round\tsize\tdnd_predict_ms\tcpp_network_ms\tpytorch_network_ms\n" >"$raw"
for round in $(seq 1 "$rounds"); do
  for size in $sizes; do
    predict=$("$dnd" predict --model "$run" --pack "$pack" --out "$work/pred_$size" \
      --predict-size "$size" --upsampling bilinear --threads "$threads" --quiet | sed -n 's/.*, \([0-9.]*\) ms\/image.*/\1/p')
    cpp=$("$dnd" train --speed-test 64x64 --batch 1 --speed-steps 1 --resnet "$resnet" \
      --threads "$threads" --infer-size "$size" --infer-runs "$runs" --quiet |
      sed -n 's/.*batch 1: \([0-9.]*\) ms\/image.*/\1/p')
    /usr/bin/python3 "$here/speed.py" --size 64x64 --batch 1 --steps 1 --resnet "$resnet" \
      --threads "$threads" --infer-size "$size" --infer-runs "$runs" --json "$work/py.json" >/dev/null
    python=$(/usr/bin/python3 -c "import json,sys; print(json.load(open(sys.argv[1]))['infer_ms_per_image'])" \
      "$work/py.json")
    printf "%s\t%s\t%s\t%s\t%s\n" "$round" "$size" "$predict" "$cpp" "$python" | tee -a "$raw"
    rm -rf "$work/pred_$size"
  done
done
/usr/bin/python3 - "$raw" "$resnet" "$threads" "$rounds" >"$work/predict_speed.md" <<'EOF'
import csv, statistics, sys
rows = list(csv.DictReader(open(sys.argv[1]), delimiter="\t"))
print(f"ResNet{sys.argv[2]}, {sys.argv[3]} threads, median over {sys.argv[4]} rounds (ms per image)\n")
print("| size | `dnd predict` (whole command) | C++ network alone | PyTorch network alone | C++ / PyTorch |")
print("|---|---|---|---|---|")
for size in dict.fromkeys(r["size"] for r in rows):
    m = {k: statistics.median(float(r[k]) for r in rows if r["size"] == size)
         for k in ("dnd_predict_ms", "cpp_network_ms", "pytorch_network_ms")}
    print(f"| {size} | {m['dnd_predict_ms']:.1f} | {m['cpp_network_ms']:.1f} | "
          f"{m['pytorch_network_ms']:.1f} | {m['cpp_network_ms'] / m['pytorch_network_ms']:.2f} |")
EOF
cat "$work/predict_speed.md"
