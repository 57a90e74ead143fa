#!/usr/bin/env bash
# CI fuzz job: libFuzzer (Debian's clang-14) with AddressSanitizer + UndefinedBehaviorSanitizer
# on the scenario parser, the calib.yaml reader and the text/CSV readers, each for a fixed number
# of inputs (BACSIM_FUZZ_RUNS, default 20000) from the committed seed corpus fuzz/corpus/<target>/.
# New inputs go to a scratch corpus, not into the repository. A crash leaves crash-* in
# $BUILD_DIR/artifacts/ and fails the job: add it as a regression test.
set -euo pipefail
cd "$(dirname "$0")/.."
BUILD_DIR="${BACSIM_FUZZ_BUILD_DIR:-build-fuzz}"
RUNS="${BACSIM_FUZZ_RUNS:-20000}"
JOBS="${BACSIM_JOBS:-$(nproc)}"
SAN="-fsanitize=fuzzer-no-link,address,undefined,float-cast-overflow -fno-sanitize-recover=all -fno-omit-frame-pointer"
start=$(date +%s)
cmake -S . -B "$BUILD_DIR" -DCMAKE_BUILD_TYPE=RelWithDebInfo -DCMAKE_CXX_COMPILER_LAUNCHER=ccache \
  -DCMAKE_C_COMPILER=clang-14 -DCMAKE_CXX_COMPILER=clang++-14 \
  -DBACSIM_WITH_SIM=OFF -DBACSIM_BUILD_TESTS=OFF -DBACSIM_BUILD_BENCHMARKS=OFF -DBACSIM_BUILD_FUZZ=ON \
  -DCMAKE_CXX_FLAGS="$SAN -DEIGEN_MALLOC_ALREADY_ALIGNED=1" -DCMAKE_EXE_LINKER_FLAGS="$SAN" > /dev/null
cmake --build "$BUILD_DIR" -j"$JOBS" --target fuzz_scenario fuzz_calib_yaml fuzz_text
built=$(date +%s)
export ASAN_OPTIONS="detect_leaks=1:halt_on_error=1"
export UBSAN_OPTIONS="print_stacktrace=1:halt_on_error=1"
mkdir -p "$BUILD_DIR/artifacts"
for target in scenario calib_yaml text; do
  scratch="$BUILD_DIR/corpus/$target"
  rm -rf "$scratch"
  mkdir -p "$scratch"
  t0=$(date +%s)
  "$BUILD_DIR/fuzz/fuzz_$target" -runs="$RUNS" -seed=1 -max_len=8192 -timeout=20 -rss_limit_mb=2048 \
    -artifact_prefix="$BUILD_DIR/artifacts/$target-" -print_final_stats=1 \
    "$scratch" "fuzz/corpus/$target" > "$BUILD_DIR/fuzz_$target.log" 2>&1 \
    || { tail -n 60 "$BUILD_DIR/fuzz_$target.log"; echo "fuzz.sh: fuzz_$target found a problem"; exit 1; }
  done_line=$(grep -E "^#[0-9]+.*DONE" "$BUILD_DIR/fuzz_$target.log" | tail -n 1 || true)
  echo "fuzz.sh: fuzz_$target: $RUNS runs, 0 crashes, $(( $(date +%s) - t0 )) s ($done_line)"
done
echo "fuzz.sh: build $((built - start)) s, fuzzing $(( $(date +%s) - built )) s"
