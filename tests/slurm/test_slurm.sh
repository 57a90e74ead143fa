#!/usr/bin/env bash
# The real Slurm test: a single-node Slurm (munged, slurmctld, slurmd on localhost, generated
# slurm.conf, no systemd) started here; a 4-task array of a short run (synthetic camera) and the
# dependent summarize job submitted with scripts/slurm/submit.sh; one task lost (cancelled), the summarize
# job then never starts, the resubmitted array finishes only what is missing; the merged
# summary.json byte-identical to a single-process run of the same scenario and seed; bad shards
# refused. The daemons are stopped by their pid files whatever happens.
#   test_slurm.sh BACSIM_EXECUTABLE SOURCE_DIR
# Exit 77 (CTest: skipped) only when the Slurm or munge binaries are not installed.
set -euo pipefail
bacsim="$(realpath "$1")"
src="$(realpath "$2")"
# shellcheck source=slurm_cluster.sh
source "$src/tests/slurm/slurm_cluster.sh"
if missing=$(slurm_cluster_have_binaries); then :; else
  echo "SKIP: '$missing' is not installed (Debian packages slurm-wlm and munge; scripts/setup.sh installs them)"
  exit 77
fi

scratch="$(mktemp -d /tmp/bacsim_slurm.XXXXXX)"
fail() {
  echo "FAIL: $*" >&2
  exit 1
}
cleanup() {
  slurm_cluster_stop
  if [ "${keep:-0}" = 1 ]; then echo "scratch kept in $scratch"; else rm -rf "$scratch"; fi
}
trap 'keep=1; cleanup' ERR
trap cleanup EXIT

cat >"$scratch/short.yaml" <<YAML
base: $src/experiments/scenarios/paper.yaml
camera: {render: false}
protocol: {tracks: 8, aided_s: 3.0, open_loop_s: 1.0, calibration_s: 30.0}
YAML

# The single-process reference.
"$bacsim" run "$scratch/short.yaml" --out "$scratch/single" --threads 2 --quiet --no-report >/dev/null

# Bad input, before any cluster: each a clear error naming the option or folder, exit != 0.
expect_error() {
  local want="$1"
  shift
  local out rc=0
  out=$("$@" 2>&1) || rc=$?
  [ "$rc" -ne 0 ] || fail "accepted: $*"
  grep -qF -- "$want" <<<"$out" || fail "'$*' said '$out', expected '$want'"
}
expect_error "--shard '0/4': K must be in 1..4" "$bacsim" run "$scratch/short.yaml" --out "$scratch/bad" --shard 0/4
expect_error "--shard '5/4': K must be in 1..4" "$bacsim" run "$scratch/short.yaml" --out "$scratch/bad" --shard 5/4
expect_error "output folder $scratch/single holds a different run" \
  "$bacsim" run "$scratch/short.yaml" --out "$scratch/single" --shard 1/4 --seed 99 --quiet

slurm_cluster_start "$scratch/slurm"
export BACSIM="$bacsim"
export SBATCH_ARGS="--chdir=$scratch --output=$scratch/%x-%A_%a.out"
submit() { bash "$src/scripts/slurm/submit.sh" run 4 "$scratch/short.yaml" "$scratch/array"; }

# First submission: task 2 is lost (cancelled while held, so that it never runs however fast the
# others are: killing it while it runs raced with its 2 tracks finishing in well under a second);
# the summarize job can then never start.
read -r _ array _ summary <<<"$(SBATCH_ARGS="$SBATCH_ARGS --hold" submit)"
scancel "${array}_2"
scontrol release "$array"
scontrol release "$summary"
for _ in $(seq 1 120); do
  # The array is done when only the summarize job is left (pending on a dependency never satisfied).
  [ -z "$(squeue -j "$array" -h 2>/dev/null)" ] && break
  sleep 1
done
[ -z "$(squeue -j "$array" -h)" ] || fail "array $array still running"
reason="$(squeue -j "$summary" -h -o '%r' 2>/dev/null || true)"
scancel "$summary" 2>/dev/null || true
[ ! -f "$scratch/array/summary.json" ] || fail "summarize ran although task 2 was cancelled (reason '$reason')"
missing=0
for k in $(seq 0 7); do [ -f "$scratch/array/tracks/$(printf 'track_%04d' "$k")/done" ] || missing=$((missing + 1)); done
echo "after killing task 2: $missing of 8 tracks missing (summarize job: $reason)"
[ "$missing" -gt 0 ] || fail "task 2 ran although it was cancelled: nothing left to resume"
expect_error "tracks missing: track_0001" "$bacsim" summarize "$scratch/array" --no-report
computed=$(cat "$scratch"/array/shards/*.json | grep -c '"stage_a_computed_here": true' || true)
[ "$computed" -le 1 ] || fail "stage A computed by $computed shards"

# Resubmitted: only what is missing is run; finished tracks are not rewritten.
declare -A inode_before
for f in "$scratch"/array/tracks/*/done "$scratch/array/stage_a.json"; do inode_before["$f"]=$(stat -c %i "$f"); done
read -r _ array2 _ summary2 <<<"$(submit)"
slurm_wait_job "$array2" 120
slurm_wait_job "$summary2" 120
[ -f "$scratch/array/summary.json" ] || fail "the summarize job $summary2 wrote no summary.json: $(cat "$scratch"/bacsim-summarize-"$summary2"* 2>/dev/null)"
for f in "${!inode_before[@]}"; do
  [ "$(stat -c %i "$f")" = "${inode_before[$f]}" ] || fail "$f was rewritten by the resubmitted array"
done
# Every track written by the shard that owns it (stage A was not recomputed: its inode is the same).
for k in $(seq 0 7); do
  d="$scratch/array/tracks/$(printf 'track_%04d' "$k")"
  grep -qx "shard=$((k % 4 + 1))/4" "$d/done" || fail "$d written by $(grep shard= "$d/done")"
done
cmp "$scratch/single/summary.json" "$scratch/array/summary.json" || fail "summary.json differs from the single-process run"
cmp "$scratch/single/tracks.csv" "$scratch/array/tracks.csv" || fail "tracks.csv differs"
[ -f "$scratch/array/report.html" ] || fail "the summarize job drew no report"
echo "PASS: 4-task Slurm array (one task cancelled, resubmitted) gives the single-process summary.json byte for byte"
