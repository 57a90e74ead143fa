#!/usr/bin/env bash
# Sets everything up, builds, and runs the main job: the default experiment (scenario `paper`,
# the paper's protocol), writing its report to out/paper/ (or the folder given as $1; out/ is ignored by git, results/ is a source folder).
set -euo pipefail
cd "$(dirname "$0")/.."
OUT="${1:-out/paper}"
bash scripts/setup.sh
bash scripts/build.sh
BUILD_DIR="${BACSIM_BUILD_DIR:-build}"
"$BUILD_DIR/experiments/bacsim" run experiments/scenarios/paper.yaml --out "$OUT" --resume
# (bacsim prints the report's path as its last line)
