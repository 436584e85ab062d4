#!/usr/bin/env bash
#SBATCH --job-name=dnd-ingest-model
#SBATCH --ntasks=1
# Stage 2 of a sharded kapture ingest (the static COLMAP model, the shard plan). Arguments: the
# `dnd ingest kapture` options (--input, --out, ...). DND: the dnd binary (default: dnd on PATH).
# Submitted by submit_ingest_kapture.sh; see README "Slurm".
set -euo pipefail
exec "${DND:-dnd}" ingest kapture "$@" --stage model --quiet
