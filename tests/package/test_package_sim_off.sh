#!/usr/bin/env bash
# A bacsim built and installed with -DBACSIM_WITH_SIM=OFF, used on a dataset the full build
# simulated: a consumer project (find_package(bacsim)) runs stages A, B and C through the library
# (tests/package/consumer/fuse_dataset.cc states its bounds), and the SIM=OFF bacsim offers
# calibrate, fuse, evaluate and summarize, refuses `run`, links no MuJoCo/OSMesa/AprilTag, runs
# calibrate + fuse, evaluates the dataset's track (the same files as the full build's evaluate,
# errors and stage A within bounds) and re-summarises a run folder and a sweep folder of the full
# build (the same summary.json and tracks.csv as the run wrote, the same sweep tables).
# Args: FULL_BUILD_DIR SOURCE_DIR
set -euo pipefail
build="$1"; src="$2"
# Inside the build folder: the same depth under ccache's base_dir every time, so the SIM=OFF
# objects come from the cache after the first run.
work="$(mktemp -d "$build/package_sim_off.XXXXXX")"
trap 'rm -rf "$work"' EXIT
fail() { echo "FAIL: $*" >&2; exit 1; }

# A short dataset: paper's rig, synthetic camera, 20 s calibration track, one 12.5 s track.
cat > "$work/short.yaml" <<YAML
base: $src/experiments/scenarios/paper.yaml
camera: {render: false}
protocol: {aided_s: 10.0, open_loop_s: 2.5, calibration_s: 20.0}
YAML
"$build/experiments/bacsim" simulate "$work/short.yaml" --out "$work/ds" --tracks 1 --calibration > "$work/simulate.log"
# What the full build makes of it: evaluate (one window of 9.5 s aided + 2.5 s open loop over the
# 12.5 s track, stage A on the calibration recording) and a two-track run of the same scenario.
eval_args=(--calibration "$work/ds/calibration" --aided-s 9.5 --open-loop-s 2.5 --no-report)
"$build/experiments/bacsim" evaluate "$work/ds/track_000" --out "$work/eval_full" "${eval_args[@]}" \
  > "$work/eval_full.log" || fail "full build's evaluate"
"$build/experiments/bacsim" run "$work/short.yaml" --out "$work/run_full" --tracks 2 --no-report > "$work/run.log" 2>&1 \
  || { tail -20 "$work/run.log"; fail "full build's run"; }

# The SIM=OFF build and install (ccache makes the rebuild cheap when it is set up); without the
# Python module, which this test does not look at (its pybind11 + LTO build alone is minutes on 2
# shared cores).
launcher=()
if command -v ccache > /dev/null; then launcher=(-DCMAKE_CXX_COMPILER_LAUNCHER=ccache); fi
cmake -S "$src" -B "$work/build" -DCMAKE_BUILD_TYPE=Release -DBACSIM_WITH_SIM=OFF -DBACSIM_BUILD_TESTS=OFF \
  -DBACSIM_BUILD_BENCHMARKS=OFF -DBACSIM_PYTHON=OFF "${launcher[@]}" > "$work/configure.log"
cmake --build "$work/build" -j"$(nproc)" > "$work/build.log" || { tail -30 "$work/build.log"; fail "SIM=OFF build"; }
cmake --install "$work/build" --prefix "$work/prefix" > "$work/install.log"
bin="$work/prefix/bin/bacsim"

# The library: stages A, B, C from a consumer project.
cmake -S "$src/tests/package/consumer" -B "$work/consumer" -DCMAKE_PREFIX_PATH="$work/prefix" \
  -DCMAKE_BUILD_TYPE=Release > "$work/consumer-configure.log"
cmake --build "$work/consumer" > "$work/consumer-build.log"
"$work/consumer/fuse_dataset" "$work/ds/calibration" "$work/ds/track_000" || fail "consumer fuse_dataset"

# The command line: no simulator linked, the subcommands on recorded data only.
if ldd "$bin" | grep -E 'mujoco|OSMesa|apriltag|libGL\.|libGLX|libEGL'; then fail "SIM=OFF bacsim links the simulator"; fi
help="$("$bin" --help)"
for c in calibrate fuse sync compare evaluate summarize; do
  grep -qE "^  $c " <<< "$help" || fail "SIM=OFF bacsim --help does not list $c"
done
for c in run simulate sweep noise; do
  if grep -qE "^  $c " <<< "$help"; then fail "SIM=OFF bacsim --help lists $c"; fi
done
set +e
err="$("$bin" run paper --out "$work/run" 2>&1)"; rc=$?
set -e
[ "$rc" = 2 ] || fail "bacsim run: exit $rc, expected 2"
grep -q "unknown subcommand 'run'" <<< "$err" || fail "bacsim run: '$err'"
[ ! -e "$work/run" ] || fail "bacsim run wrote $work/run"
"$bin" calibrate "$work/ds/calibration" --out "$work/calib.yaml" > "$work/calibrate.log" || fail "calibrate"
"$bin" fuse "$work/ds/track_000" --calib "$work/calib.yaml" --out "$work/fused" --open-loop-s 2.5 --bac2 1,2 \
  > "$work/fuse.log" || fail "fuse"
[ -s "$work/fused/tracks.csv" ] || fail "fuse wrote no tracks.csv"
grep -q '^  bac ' "$work/fuse.log" || fail "fuse printed no BAC errors"

# evaluate: the same files as the full build's (same code, same input), and numbers that fail when
# the pipeline breaks: every method's mean open-loop error below 20 mrad at every horizon (about
# 0.2-7 mrad here; a wrong clock offset or calibration gives tens to hundreds), stage A's chi2/dof
# of every IMU within 0.8..1.25 (about 0.97-0.98 here).
"$bin" evaluate "$work/ds/track_000" --out "$work/eval" "${eval_args[@]}" > "$work/eval.log" \
  || { cat "$work/eval.log"; fail "SIM=OFF evaluate"; }
for f in tracks.csv summary.json axis_choice.csv exclusions.csv; do
  cmp -s "$work/eval_full/$f" "$work/eval/$f" || fail "SIM=OFF evaluate: $f differs from the full build's"
done
awk '
  /^mean open-loop error/ { table = 1; next }
  table && /^  method/ { next }
  table && /^  [a-z]/ { n++; for (i = 2; i <= NF; i++) if ($i != "-" && ($i + 0 >= 20 || $i + 0 <= 0)) bad = bad " " $1 "=" $i }
  table && !/^  / { table = 0 }
  / stage A: chi2\/dof / { for (i = 1; i <= NF; i++) if ($i == "chi2/dof") { c = $(i + 1) + 0; k++; if (c < 0.8 || c > 1.25) bad = bad " chi2/dof=" c } }
  END { if (n < 5 || k != 3 || bad != "") { print "methods " n ", stage A lines " k ", out of bounds:" bad; exit 1 } }
' "$work/eval.log" || { cat "$work/eval.log"; fail "SIM=OFF evaluate: errors or stage A out of bounds"; }
grep -q "scored against ground truth" "$work/eval.log" || fail "SIM=OFF evaluate did not score against the truth"

# summarize: the full build's run folder without its summary, re-summarised by the SIM=OFF bacsim,
# gives back the files the run wrote, byte for byte.
mkdir "$work/run_written"
mv "$work/run_full/summary.json" "$work/run_full/tracks.csv" "$work/run_written/"
"$bin" summarize "$work/run_full" --no-report > "$work/summarize.log" || { cat "$work/summarize.log"; fail "SIM=OFF summarize"; }
for f in summary.json tracks.csv; do
  cmp -s "$work/run_written/$f" "$work/run_full/$f" || fail "SIM=OFF summarize: $f differs from what the run wrote"
done
grep -q "^tracks: 2 included, 0 excluded" "$work/summarize.log" || fail "SIM=OFF summarize: '$(head -1 "$work/summarize.log")'"
# A sweep folder: the full build's two-point sweep, summarised by the full build and then by the
# SIM=OFF bacsim: the same sweep.csv, sweep.json and point summaries, byte for byte.
"$build/experiments/bacsim" sweep "$work/short.yaml" --out "$work/sweep" --tracks 2 --set protocol.bac_window=10,30 \
  --no-report --quiet > "$work/sweep.log" 2>&1 || { tail -20 "$work/sweep.log"; fail "full build's sweep"; }
"$build/experiments/bacsim" summarize "$work/sweep" --no-report > "$work/sweep_summarize_full.log" \
  || fail "full build's summarize of the sweep"
mkdir "$work/sweep_written"
cp "$work/sweep/sweep.csv" "$work/sweep/sweep.json" "$work/sweep_written/"
cp "$work/sweep/points/01_protocol.bac_window=30/summary.json" "$work/sweep_written/point1_summary.json"
rm "$work/sweep/sweep.csv" "$work/sweep/sweep.json" "$work/sweep/points/01_protocol.bac_window=30/summary.json"
"$bin" summarize "$work/sweep" --no-report --threads 2 > "$work/sweep_summarize.log" \
  || { cat "$work/sweep_summarize.log"; fail "SIM=OFF summarize of a sweep folder"; }
for f in sweep.csv sweep.json; do
  cmp -s "$work/sweep_written/$f" "$work/sweep/$f" || fail "SIM=OFF summarize: the sweep's $f differs from the full build's"
done
cmp -s "$work/sweep_written/point1_summary.json" "$work/sweep/points/01_protocol.bac_window=30/summary.json" \
  || fail "SIM=OFF summarize: point 1's summary.json differs from the full build's"
grep -q "^2 points summarised" "$work/sweep_summarize.log" || fail "SIM=OFF summarize of a sweep: '$(head -1 "$work/sweep_summarize.log")'"
# A sweep folder whose grid cannot be read is refused, naming the file.
mkdir "$work/sweep_bad" && : > "$work/sweep_bad/sweep.id"
set +e
err="$("$bin" summarize "$work/sweep_bad" 2>&1)"; rc=$?
set -e
[ "$rc" = 1 ] || fail "SIM=OFF summarize of a broken sweep folder: exit $rc, expected 1"
grep -q "sweep folder $work/sweep_bad has no sweep.grid.json" <<< "$err" || fail "SIM=OFF summarize of a broken sweep folder: '$err'"
echo "SIM=OFF package: consumer and CLI (calibrate, fuse, evaluate, summarize of a run and a sweep) pass"
