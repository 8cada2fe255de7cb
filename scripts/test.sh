#!/usr/bin/env bash
# Sets up (scripts/setup.sh: Debian packages, configure, build) and runs the
# whole test suite with ctest. Usage: scripts/test.sh [extra ctest args]
set -euo pipefail
cd "$(dirname "$0")/.."
scripts/setup.sh
ctest --test-dir build -j "$(nproc)" --output-on-failure --timeout 900 "$@"
