#!/usr/bin/env bash
# One task of a job array running `bacsim sweep` in shards (points x shards): task K runs shard
# K/N of every point's tracks into the shared sweep folder.
#   sbatch --array=1-N sweep_array.sbatch N SCENARIO OUT --set KEY=V1,V2 ... [bacsim sweep options...]
# Resources of one task: one core; memory as for run_array.sbatch.
#SBATCH --job-name=bacsim-sweep
#SBATCH --cpus-per-task=1
#SBATCH --mem=1G
#SBATCH --time=04:00:00
#SBATCH --output=bacsim-sweep-%A_%a.out
set -euo pipefail
shards="$1"
scenario="$2"
out="$3"
shift 3
exec "${BACSIM:-bacsim}" sweep "$scenario" --out "$out" --shard "${SLURM_ARRAY_TASK_ID}/${shards}" \
  --threads "${SLURM_CPUS_PER_TASK:-1}" --quiet --no-report "$@"
