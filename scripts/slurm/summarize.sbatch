#!/usr/bin/env bash
# The summary, figures and report of a run or sweep folder once its array has finished:
#   sbatch --dependency=afterok:ARRAY_JOB_ID summarize.sbatch OUT [bacsim summarize options...]
# One core, about 200 MB (statistics and matplotlib).
#SBATCH --job-name=bacsim-summarize
#SBATCH --cpus-per-task=1
#SBATCH --mem=1G
#SBATCH --time=00:30:00
#SBATCH --output=bacsim-summarize-%j.out
set -euo pipefail
out="$1"
shift
exec "${BACSIM:-bacsim}" summarize "$out" --threads "${SLURM_CPUS_PER_TASK:-1}" "$@"
