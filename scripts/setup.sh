#!/usr/bin/env bash
# Installs the Debian packages holefill needs (idempotent; as root, or with
# sudo), then configures and builds into build/. Usage: scripts/setup.sh
set -euo pipefail
cd "$(dirname "$0")/.."

packages=(build-essential cmake pkg-config libgtest-dev libbenchmark-dev libcli11-dev
  libfmt-dev nlohmann-json3-dev libtbb-dev libpng-dev jq libeigen3-dev libnanoflann-dev help2man
  pybind11-dev python3-dev python3-numpy python3-pytest)
missing=()
for p in "${packages[@]}"; do
  dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || missing+=("$p")
done
if [ ${#missing[@]} -gt 0 ]; then
  sudo=""; [ "$(id -u)" -ne 0 ] && sudo="sudo"
  echo "setup: installing ${missing[*]}"
  $sudo apt-get update -qq
  DEBIAN_FRONTEND=noninteractive $sudo apt-get install -y -qq "${missing[@]}" >/dev/null
fi

cmake -S . -B build -DCMAKE_BUILD_TYPE=Release ${HOLEFILL_CMAKE_ARGS:-} >/dev/null
cmake --build build -j "$(nproc)"
