#!/bin/bash
# Step time of `dnd train` with --fsc-neighbours one and both, each with and without
# --channels-last, on one tiny pack (model/testing/tiny_pack.h, written by model_trainer_test's
# TrainerBench.DISABLED_WriteTinyPack), the four runs interleaved REPEATS times so that a busy
# machine slows them alike. Prints, per run, the median seconds of steps 2..N (from log.csv's
# cumulative images_per_s) and the mean L_f, then the median over the repeats per config.
# Usage: model/bench/fsc_step_time.sh BUILD_DIR WORK [STEPS] [REPEATS] [WxH] [RESNET]
# (BUILD_DIR holds bin/dnd and tests/model_trainer_test)
set -euo pipefail
build=${1:?usage: fsc_step_time.sh BUILD_DIR WORK [STEPS] [REPEATS] [WxH] [RESNET]}
work=${2:?usage: fsc_step_time.sh BUILD_DIR WORK [STEPS] [REPEATS] [WxH] [RESNET]}
steps=${3:-12}
repeats=${4:-2}
size=${5:-128x96}
resnet=${6:-18}
batch=4
mkdir -p "$work"
rm -rf "$work/pack"
DND_BENCH_PACK="$work/pack" DND_BENCH_FRAMES=$((steps * batch)) DND_BENCH_WIDTH=${size%x*} \
  DND_BENCH_HEIGHT=${size#*x} "$build/tests/model_trainer_test" --gtest_also_run_disabled_tests \
  --gtest_filter=TrainerBench.DISABLED_WriteTinyPack > "$work/pack.log"
declare -A flags=([one]="--fsc-neighbours one" [both]="--fsc-neighbours both"
                  [one-cl]="--fsc-neighbours one --channels-last"
                  [both-cl]="--fsc-neighbours both --channels-last")
for r in $(seq 1 "$repeats"); do
  for config in one both one-cl both-cl; do
    run="$work/run_${config}_$r"
    rm -rf "$run"
    # shellcheck disable=SC2086
    nice -n 19 "$build/bin/dnd" train --pack "$work/pack" --out "$run" --resnet "$resnet" \
      --batch "$batch" --epochs 1 --max-steps "$steps" --threads 1 --workers 1 --quiet \
      ${flags[$config]} > "$run.log"
    /usr/bin/python3 - "$run/log.csv" "$config" "$r" "$batch" <<'PY'
import csv, statistics, sys
rows = list(csv.DictReader(open(sys.argv[1])))
batch = int(sys.argv[4])
t = [int(x["step"]) * batch / float(x["images_per_s"]) for x in rows]
step_s = [b - a for a, b in zip(t, t[1:])]  # steps 2..N
print(f"{sys.argv[2]} repeat {sys.argv[3]}: median step {statistics.median(step_s):.3f} s over "
      f"{len(step_s)} steps, mean L_f {statistics.mean(float(x['flow_shape']) for x in rows):.4g}",
      flush=True)
PY
  done
done | tee "$work/fsc_step_time.txt"
/usr/bin/python3 - "$work/fsc_step_time.txt" <<'PY'
import collections, re, statistics, sys
seconds = collections.defaultdict(list)
for line in open(sys.argv[1]):
    m = re.match(r"(\S+) repeat \d+: median step ([0-9.]+) s", line)
    if m:
        seconds[m.group(1)].append(float(m.group(2)))
base = statistics.median(seconds["one"])
for config, values in seconds.items():
    median = statistics.median(values)
    print(f"{config}: median step {median:.3f} s ({median / base:.2f}x one) over {len(values)} runs")
PY
