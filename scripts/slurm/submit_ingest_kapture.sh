#!/usr/bin/env bash
# Submits a sharded `dnd ingest kapture` to Slurm as three dependent jobs: the model stage, a job
# array of N frame shards after it (--dependency=afterok), and the merge after the whole array.
#   scripts/slurm/submit_ingest_kapture.sh [--shards N] [--dnd PATH] [--wait] [--logs DIR] \
#       -- --input CAP/kapture --out SPLIT [other ingest options]
# Prints the three job ids. --wait blocks until the merge has finished and exits non-zero when
# any of the jobs failed. Extra sbatch options (partition, time, memory) go in SBATCH_* variables,
# which sbatch reads itself.
set -euo pipefail
here=$(cd "$(dirname "$0")" && pwd)
shards=4
dnd=$(command -v dnd || true)
wait=0
logs=""
while [ $# -gt 0 ]; do
  case "$1" in
    --shards) shards=$2; shift 2 ;;
    --dnd) dnd=$2; shift 2 ;;
    --wait) wait=1; shift ;;
    --logs) logs=$2; shift 2 ;;
    --) shift; break ;;
    *) echo "error: submit_ingest_kapture.sh: unknown option $1 (ingest options go after --)" >&2; exit 1 ;;
  esac
done
[ -n "$dnd" ] && [ -x "$dnd" ] || { echo "error: submit_ingest_kapture.sh: no dnd binary (pass --dnd PATH)" >&2; exit 1; }
[[ "$shards" =~ ^[1-9][0-9]*$ ]] || { echo "error: submit_ingest_kapture.sh: --shards must be a positive integer" >&2; exit 1; }
[ $# -gt 0 ] || { echo "error: submit_ingest_kapture.sh: no ingest options after --" >&2; exit 1; }
export DND=$dnd
log_args=()
if [ -n "$logs" ]; then
  mkdir -p "$logs"
  log_args=(--output "$logs/%x-%A_%a.out")
fi
model=$(sbatch --parsable "${log_args[@]}" "$here/ingest_model.sbatch" "$@")
frames=$(sbatch --parsable "${log_args[@]}" --dependency="afterok:$model" --array="0-$((shards - 1))" \
  "$here/ingest_frames.sbatch" "$@")
wait_args=()
[ "$wait" -eq 1 ] && wait_args=(--wait)
echo "model $model"
echo "frames $frames (array 0-$((shards - 1)))"
if [ "$wait" -eq 1 ]; then
  echo "merge: submitted with --wait"
fi
sbatch --parsable "${log_args[@]}" "${wait_args[@]}" --dependency="afterok:$frames" --kill-on-invalid-dep=yes \
  "$here/ingest_merge.sbatch" "$@" | sed 's/^/merge /'
