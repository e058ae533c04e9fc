#!/usr/bin/env bash
# Installs the Debian 12 packages debris needs to build, test and run. Idempotent: packages
# already installed are not touched, so it is cheap to run before every build.
set -euo pipefail

packages=(
  build-essential cmake ninja-build pkg-config
  libgrpc++-dev protobuf-compiler-grpc libprotobuf-dev protobuf-compiler
  libhdf5-dev libeigen3-dev libsqlite3-dev libcli11-dev libspdlog-dev libssl-dev openssl
  libgtest-dev libgmock-dev libbenchmark-dev
)

# --bench: also what the side-by-side benchmarks need (LAMMPS for the DEM chute of
# ../shared/bench/dem-chute, python3 for its initial state).
if [ "${1:-}" = "--bench" ]; then
  packages+=(lammps python3)
fi

missing=()
for p in "${packages[@]}"; do
  dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || missing+=("$p")
done
if [ ${#missing[@]} -eq 0 ]; then
  exit 0
fi

echo "deploy/setup.sh: installing ${missing[*]}"
sudo=""
if [ "$(id -u)" -ne 0 ]; then
  sudo="sudo"
fi
export DEBIAN_FRONTEND=noninteractive
$sudo apt-get update -qq
$sudo apt-get install -y -qq --no-install-recommends "${missing[@]}"
