#!/usr/bin/env bash
# CTest "slurm_ingest_kapture" (labels slow, slurm): brings up a single-node Slurm
# (local_slurm.sh), runs a sharded `dnd ingest kapture` through submit_ingest_kapture.sh (model
# job, a 3-task frame array, merge, chained with afterok) on a small synthetic metro capture, and
# checks that the merged split equals `--stage all` file for file (provenance aside). Both reuse
# one COLMAP model (--colmap-model), since COLMAP is not bit-deterministic. Exit 77 (a skip, with
# the reason) when Slurm cannot start here.
#   slurm_ingest_slow_test.sh DND WORK
set -euo pipefail
dnd=$1
work=$2
here=$(cd "$(dirname "$0")" && pwd)
rm -rf "$work"
mkdir -p "$work"
"$here/local_slurm.sh" start "$work/slurm" || exit $?
trap '"$here/local_slurm.sh" stop "$work/slurm"' EXIT
export SLURM_CONF="$work/slurm/slurm.conf"

"$dnd" synth --preset metro --frames 8 --cameras 2 --width 320 --height 240 --seed 4 \
  --out "$work/cap" --quiet --no-ply > /dev/null
common=(--input "$work/cap/kapture" --masks "$work/cap/oracle/kapture/masks" --mask-source oracle
        --world-up 0,0,1 --threads 1)
"$dnd" ingest kapture "${common[@]}" --out "$work/colmap_run" --quiet > /dev/null
model="$work/colmap_run/colmap/sparse"
[ -d "$model" ] || { echo "FAIL: no COLMAP model at $model" >&2; exit 1; }
"$dnd" ingest kapture "${common[@]}" --colmap-model "$model" --out "$work/all" --quiet > /dev/null

"$here/submit_ingest_kapture.sh" --shards 3 --dnd "$dnd" --wait --logs "$work/logs" -- \
  "${common[@]}" --colmap-model "$model" --out "$work/sharded"
[ -f "$work/sharded/split.json" ] || { echo "FAIL: the merge wrote no split.json" >&2; exit 1; }

# Slurm really ran three array tasks: one log per task.
n_logs=$(ls "$work/logs" | grep -c '^dnd-ingest-frames-' || true)
[ "$n_logs" -eq 3 ] || { echo "FAIL: $n_logs frame-shard logs, expected 3" >&2; exit 1; }

# Every file but provenance and split.json byte-identical; split.json equal without provenance.
if ! diff -r -q -x provenance.json -x split.json -x shards "$work/all" "$work/sharded"; then
  echo "FAIL: the sharded split differs from --stage all" >&2
  exit 1
fi
/usr/bin/python3 - "$work/all/split.json" "$work/sharded/split.json" <<'PY'
import json, sys
a, b = (json.load(open(p)) for p in sys.argv[1:3])
for d in (a, b):
    d.pop("provenance", None)
    d.get("ingest_summary", {}).pop("seconds", None)
if a != b:
    keys = sorted(k for k in set(a) | set(b) if a.get(k) != b.get(k))
    sys.exit("FAIL: split.json differs in " + ", ".join(keys))
PY
frames=$(wc -l < "$work/sharded/frames.jsonl")
echo "slurm ingest: 3 shards merged, $frames frames, identical to --stage all"
