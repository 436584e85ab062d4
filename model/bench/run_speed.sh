#!/bin/bash
# Side-by-side speed of the DnD network: C++ LibTorch (`dnd train --speed-test`) and the same
# network in PyTorch Python (model/bench/speed.py), one after the other on the same machine.
# Usage: model/bench/run_speed.sh DND_BINARY [THREADS] [STEPS]
set -euo pipefail
dnd=${1:?usage: run_speed.sh DND_BINARY [THREADS] [STEPS]}
threads=${2:-2}
steps=${3:-5}
here=$(dirname "$0")
for size in 256x192 384x288; do
  "$dnd" train --speed-test "$size" --batch 4 --speed-steps "$steps" --threads "$threads" --infer-size 1024x768 --infer-runs 3
  /usr/bin/python3 "$here/speed.py" --size "$size" --batch 4 --steps "$steps" --threads "$threads" --infer-size 1024x768 --infer-runs 3
done
