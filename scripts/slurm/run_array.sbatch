#!/usr/bin/env bash
# One task of a job array running `bacsim run` in shards: task K of the array runs shard K/N of the
# tracks into the shared run folder (on a file system every node sees).
#   sbatch --array=1-N run_array.sbatch N SCENARIO OUT [bacsim run options...]
# Resources of one task: one core and its thread; the rendered camera needs about 350 MB, the
# synthetic one under 100 MB. Stage A runs once, in whichever task gets to it first; the others
# wait for its result (--wait-stage-a). BACSIM names the bacsim executable (default: on PATH).
#SBATCH --job-name=bacsim-run
#SBATCH --cpus-per-task=1
#SBATCH --mem=1G
#SBATCH --time=02:00:00
#SBATCH --output=bacsim-run-%A_%a.out
set -euo pipefail
shards="$1"
scenario="$2"
out="$3"
shift 3
exec "${BACSIM:-bacsim}" run "$scenario" --out "$out" --shard "${SLURM_ARRAY_TASK_ID}/${shards}" \
  --threads "${SLURM_CPUS_PER_TASK:-1}" --quiet --no-report "$@"
