#!/usr/bin/env bash
# Installs every build and run dependency of bacsim from Debian 12 packages.
# Run as root on a fresh machine. Safe to run again.
set -euo pipefail
export DEBIAN_FRONTEND=noninteractive
SUDO=""
[ "$(id -u)" -eq 0 ] || SUDO="sudo"
$SUDO apt-get update -qq
$SUDO apt-get install -y -qq --no-install-recommends \
  build-essential cmake pkg-config git \
  libeigen3-dev libceres-dev libgoogle-glog-dev libgflags-dev \
  libmujoco-dev libqhull-dev libosmesa6-dev libapriltag-dev \
  libgtest-dev libgmock-dev libbenchmark-dev \
  libyaml-cpp-dev nlohmann-json3-dev libcli11-dev libpng-dev zlib1g-dev \
  python3 python3-numpy python3-matplotlib python3-yaml \
  python3-scipy python3-pandas python3-pytest python3-dev pybind11-dev chromium \
  slurm-wlm munge clang-14 libclang-rt-14-dev clang-format ccache
