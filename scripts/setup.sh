#!/usr/bin/env bash
# Installs every Debian 12 package that molmesh needs to build, test and run its examples.
# Idempotent: apt-get skips what is already installed. Must run as root.
set -euo pipefail

if [ "$(id -u)" -ne 0 ]; then
  echo "setup.sh: run as root (it installs Debian packages with apt-get)" >&2
  exit 1
fi

packages=(
  # toolchain
  build-essential cmake ccache pkg-config git python3
  # mesher
  libeigen3-dev libtet1.5-dev libgmsh-dev gemmi-dev tao-pegtl-dev libcli11-dev nlohmann-json3-dev zlib1g-dev
  # reports (PNG images)
  libcairo2-dev fonts-dejavu-core
  # solver
  libdeal.ii-dev openmpi-bin
  # tests and benchmarks; clang with libFuzzer for the parsers' fuzzers
  libgtest-dev libgmock-dev libbenchmark-dev clang-14 libclang-rt-14-dev
  # reference programs and data: APBS (potentials, mache.pqr), pdb2pqr, FreeSASA
  apbs pdb2pqr freesasa
)

export DEBIAN_FRONTEND=noninteractive
stamp=/var/lib/apt/periodic/molmesh-update-stamp
if [ ! -f "$stamp" ] || [ -n "$(find "$stamp" -mmin +1440 2>/dev/null)" ]; then
  apt-get update -q
  mkdir -p "$(dirname "$stamp")" && touch "$stamp"
fi
apt-get install -y -q --no-install-recommends "${packages[@]}"
