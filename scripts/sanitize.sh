#!/usr/bin/env bash
# CI sanitizer job: an AddressSanitizer + UndefinedBehaviorSanitizer build (float-cast-overflow
# included, no recovery: the first finding fails) of the unit tests and the bacsim CLI into
# build-asan/, then `ctest -L '^(unit|cli)$'`: the unit tests and every test of the command line
# (tests/cli, label cli), its end-to-end ones (label e2e;cli: sessions, evaluate/calibrate/fuse on
# recordings) included, each running the instrumented bacsim on real simulated data. They add
# about 35 s of tests in a release build, 2-4 minutes instrumented on 2 cores; they need no
# target beyond bacsim. A finding exits with status 66, never 1 or 2, so that a test expecting a
# refusal cannot mistake a sanitizer abort for one.
# Debian's Ceres, MuJoCo and Mesa are not instrumented: Eigen must not assume their allocations
# are 16-byte aligned beyond malloc's (EIGEN_MALLOC_ALREADY_ALIGNED=1), and the leaks of the
# OSMesa/llvmpipe stack are suppressed by library name in scripts/sanitize.supp (none of ours).
# No Python module (BACSIM_PYTHON=OFF): an instrumented extension cannot load into Debian's
# uninstrumented python3 (the ASan runtime must come first).
set -euo pipefail
cd "$(dirname "$0")/.."
BUILD_DIR="${BACSIM_ASAN_BUILD_DIR:-build-asan}"
SAN="-fsanitize=address,undefined,float-cast-overflow -fno-sanitize-recover=all -fno-omit-frame-pointer"
JOBS="${BACSIM_JOBS:-$(nproc)}"
start=$(date +%s)
cmake -S . -B "$BUILD_DIR" -DCMAKE_BUILD_TYPE=RelWithDebInfo -DCMAKE_CXX_COMPILER_LAUNCHER=ccache \
  -DBACSIM_BUILD_BENCHMARKS=OFF -DBACSIM_PYTHON=OFF \
  -DCMAKE_CXX_FLAGS="$SAN -DEIGEN_MALLOC_ALREADY_ALIGNED=1" \
  -DCMAKE_EXE_LINKER_FLAGS="$SAN" -DCMAKE_SHARED_LINKER_FLAGS="$SAN" > /dev/null
cmake --build "$BUILD_DIR" -j"$JOBS" --target unit_tests bacsim
built=$(date +%s)
export ASAN_OPTIONS="detect_leaks=1:halt_on_error=1:abort_on_error=0:detect_stack_use_after_return=1:strict_string_checks=1:exitcode=66"
export UBSAN_OPTIONS="print_stacktrace=1:halt_on_error=1:exitcode=66"
export LSAN_OPTIONS="suppressions=$PWD/scripts/sanitize.supp:print_suppressions=0"
ctest --test-dir "$BUILD_DIR" -L '^(unit|cli)$' --output-on-failure -j"$JOBS" --timeout 600
end=$(date +%s)
echo "sanitize.sh: build $((built - start)) s, tests $((end - built)) s"
