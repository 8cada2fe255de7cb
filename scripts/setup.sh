#!/usr/bin/env bash
# Installs the Debian packages holefill needs (idempotent; as root, or with
# sudo), the viewer's npm packages (web/package-lock.json: three.js, which
# the binary embeds, and playwright-core for the browser tests, which drive
# Debian's chromium: no browser download), then configures and builds into
# build/. Usage: scripts/setup.sh
set -euo pipefail
cd "$(dirname "$0")/.."

# libopenvdb-dev's headers and find module also need Boost (Math.h includes
# boost/numeric, FindOpenVDB asks for Boost.Iostreams), which the Debian
# package does not pull in: libboost-iostreams-dev brings both. python3-distributed
# is Dask distributed (dask-scheduler, dask-worker), for reconstruct --bricks.
packages=(build-essential cmake pkg-config libgtest-dev libbenchmark-dev libcli11-dev
  libfmt-dev nlohmann-json3-dev libtbb-dev libpng-dev jq libeigen3-dev libnanoflann-dev help2man
  pybind11-dev python3-dev python3-numpy python3-pytest python3-distributed libcpp-httplib-dev chromium nodejs
  libopenvdb-dev libboost-iostreams-dev clang-format clang-tidy)
# Debian's npm is its own package; NodeSource's nodejs bundles it.
command -v npm >/dev/null || packages+=(npm)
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

# npm ci again only when the lock file changed since the last install.
if [ ! -f web/node_modules/.package-lock.json ] || [ web/package-lock.json -nt web/node_modules/.package-lock.json ]; then
  echo "setup: npm ci in web/"
  (cd web && PLAYWRIGHT_SKIP_BROWSER_DOWNLOAD=1 npm ci --no-audit --no-fund --loglevel=error)
fi

# Both optional parts, so that a missing dependency fails here rather than
# leaving commands out (cmake/features.cmake).
cmake -S . -B build -DCMAKE_BUILD_TYPE=Release -DHOLEFILL_WITH_VDB=ON -DHOLEFILL_WITH_VIEWER=ON \
  ${HOLEFILL_CMAKE_ARGS:-} >/dev/null
cmake --build build -j "$(nproc)"
