#!/usr/bin/env bash
#SBATCH --job-name=dnd-ingest-frames
#SBATCH --ntasks=1
# One shard of the frame stage of a kapture ingest, as a job-array task: task I of an array of N
# tasks runs `--stage frames --shard I/N` (the array must be 0..N-1). Arguments as
# ingest_model.sbatch.
set -euo pipefail
: "${SLURM_ARRAY_TASK_ID:?submit as a job array (sbatch --array=0-N-1)}"
: "${SLURM_ARRAY_TASK_COUNT:?submit as a job array (sbatch --array=0-N-1)}"
exec "${DND:-dnd}" ingest kapture "$@" --stage frames \
  --shard "${SLURM_ARRAY_TASK_ID}/${SLURM_ARRAY_TASK_COUNT}" --quiet
