#!/usr/bin/env bash
#SBATCH --job-name=dnd-train
#SBATCH --ntasks=1
#SBATCH --cpus-per-task=2
# `dnd train` under Slurm: arguments are the train options (--pack, --out, --max-steps, ...); the
# thread count follows the allocation. One task: `dnd train --distributed` (c10d over Slurm's
# SLURM_PROCID / SLURM_NTASKS) is not built yet, so more tasks would train independent copies.
set -euo pipefail
exec srun "${DND:-dnd}" train "$@" --threads "${SLURM_CPUS_PER_TASK:-1}"
