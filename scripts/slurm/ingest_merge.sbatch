#!/usr/bin/env bash
#SBATCH --job-name=dnd-ingest-merge
#SBATCH --ntasks=1
# The merge of a sharded kapture ingest (writes split.json and frames.jsonl once every shard is
# done). Arguments as ingest_model.sbatch.
set -euo pipefail
exec "${DND:-dnd}" ingest kapture "$@" --stage merge --quiet
