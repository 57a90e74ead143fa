#!/usr/bin/env bash
# Submits a sharded bacsim run or sweep as a Slurm job array plus the summarize job that starts
# when every task has succeeded (--dependency=afterok), and prints both job ids.
#   submit.sh run   N SCENARIO OUT [bacsim run options...]
#   submit.sh sweep N SCENARIO OUT --set KEY=V1,V2 ... [bacsim sweep options...]
# Environment: BACSIM (the bacsim executable, default on PATH; passed to the jobs),
# SBATCH_ARGS (extra sbatch options for every job, e.g. "--partition=short --output=logs/%x-%A_%a.out").
# Resubmitting the same command after a failure runs only what is missing: finished tracks are kept.
set -euo pipefail
here="$(cd "$(dirname "$0")" && pwd)"
kind="$1"
shards="$2"
scenario="$3"
out="$4"
shift 4
case "$kind" in
  run) script="$here/run_array.sbatch" ;;
  sweep) script="$here/sweep_array.sbatch" ;;
  *) echo "submit.sh: error: first argument must be run or sweep, got '$kind'" >&2; exit 2 ;;
esac
if ! [[ "$shards" =~ ^[1-9][0-9]*$ ]]; then
  echo "submit.sh: error: N must be a whole number >= 1, got '$shards'" >&2
  exit 2
fi
export BACSIM="${BACSIM:-bacsim}"
# shellcheck disable=SC2086
array=$(sbatch --parsable --export=ALL ${SBATCH_ARGS:-} --array="1-$shards" "$script" "$shards" "$scenario" "$out" "$@")
array="${array%%;*}"
# shellcheck disable=SC2086
summary=$(sbatch --parsable --export=ALL ${SBATCH_ARGS:-} --dependency="afterok:$array" "$here/summarize.sbatch" "$out")
summary="${summary%%;*}"
echo "array $array summarize $summary"
