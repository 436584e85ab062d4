#!/usr/bin/env bash
#SBATCH --job-name=dnd-train
#SBATCH --ntasks=2
#SBATCH --cpus-per-task=1
# Distributed `dnd train` under Slurm: one rank per task (`sbatch --ntasks N` overrides the 2
# above), each `dnd train --distributed` reading SLURM_PROCID / SLURM_NTASKS / SLURM_LOCALID and
# the first host of SLURM_JOB_NODELIST (model/distributed_env.h); the port is MASTER_PORT when
# set, else 29500 + SLURM_JOB_ID % 1000. Arguments are the train options (--pack, --out,
# --batch per rank, --max-steps, ...); each rank's thread count follows its allocation.
#   sbatch [--ntasks N] scripts/slurm/train.sbatch --pack PACK --out RUN [train options]
set -euo pipefail
exec srun "${DND:-dnd}" train "$@" --distributed --threads "${SLURM_CPUS_PER_TASK:-1}"
