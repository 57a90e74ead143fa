#!/usr/bin/env bash
# A bacsim built and installed with -DBACSIM_WITH_SIM=OFF, used on a dataset the full build
# simulated: a consumer project (find_package(bacsim)) runs stages A, B and C through the library
# (tests/package/consumer/fuse_dataset.cc states its bounds), and the SIM=OFF bacsim offers
# calibrate and fuse, refuses `run`, links no MuJoCo/OSMesa/AprilTag, and runs calibrate + fuse.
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

# The SIM=OFF build and install (ccache makes the rebuild cheap when it is set up).
launcher=()
if command -v ccache > /dev/null; then launcher=(-DCMAKE_CXX_COMPILER_LAUNCHER=ccache); fi
cmake -S "$src" -B "$work/build" -DCMAKE_BUILD_TYPE=Release -DBACSIM_WITH_SIM=OFF -DBACSIM_BUILD_TESTS=OFF \
  -DBACSIM_BUILD_BENCHMARKS=OFF "${launcher[@]}" > "$work/configure.log"
cmake --build "$work/build" -j"$(nproc)" > "$work/build.log" || { tail -30 "$work/build.log"; fail "SIM=OFF build"; }
cmake --install "$work/build" --prefix "$work/prefix" > "$work/install.log"
bin="$work/prefix/bin/bacsim"

# The library: stages A, B, C from a consumer project.
cmake -S "$src/tests/package/consumer" -B "$work/consumer" -DCMAKE_PREFIX_PATH="$work/prefix" \
  -DCMAKE_BUILD_TYPE=Release > "$work/consumer-configure.log"
cmake --build "$work/consumer" > "$work/consumer-build.log"
"$work/consumer/fuse_dataset" "$work/ds/calibration" "$work/ds/track_000" || fail "consumer fuse_dataset"

# The command line: no simulator linked, dataset subcommands only.
if ldd "$bin" | grep -E 'mujoco|OSMesa|apriltag|libGL\.|libGLX|libEGL'; then fail "SIM=OFF bacsim links the simulator"; fi
help="$("$bin" --help)"
for c in calibrate fuse; do grep -qE "^  $c " <<< "$help" || fail "SIM=OFF bacsim --help does not list $c"; done
for c in run simulate sweep; do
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
echo "SIM=OFF package: consumer and CLI pass"
