#!/usr/bin/env bash
# Builds one libFuzzer target (fuzz/<TARGET>.cpp) with clang, ASan and UBSan
# into build-fuzz/ and runs it for SECONDS, failing on any crash, sanitizer
# report, timeout or out-of-memory.
#
# Usage: scripts/fuzz.sh [TARGET] [SECONDS]      defaults: fuzz_ply 60
#
# The corpus starts from the committed seeds in fuzz/seeds/<TARGET>/ (read
# only) and grows in fuzz/corpus-work/<TARGET>/ (git-ignored); a dictionary
# fuzz/<TARGET>.dict is used when present. Crashing inputs are written to
# build-fuzz/artifacts/<TARGET>/. HOLEFILL_FUZZ_JOBS sets build parallelism
# (default 2).
set -euo pipefail
cd "$(dirname "$0")/.."

target=${1:-fuzz_ply}
seconds=${2:-60}
if [[ ! $seconds =~ ^[0-9]+$ ]] || (( seconds < 1 )); then
  echo "fuzz.sh: SECONDS must be a positive whole number, got '$seconds'" >&2
  exit 1
fi
if [[ ! -f fuzz/$target.cpp ]]; then
  echo "fuzz.sh: no fuzz/$target.cpp (targets: $(cd fuzz && ls fuzz_*.cpp 2>/dev/null | sed 's/\.cpp$//' | tr '\n' ' '))" >&2
  exit 1
fi

CC=clang CXX=clang++ cmake -S . -B build-fuzz -DCMAKE_CXX_COMPILER=clang++ -DCMAKE_BUILD_TYPE=RelWithDebInfo \
  -DHOLEFILL_BUILD_FUZZ=ON -DHOLEFILL_BUILD_TESTS=OFF -DHOLEFILL_BUILD_BENCH=OFF >/dev/null
cmake --build build-fuzz -j "${HOLEFILL_FUZZ_JOBS:-2}" --target "$target"

corpus=fuzz/corpus-work/$target
artifacts=build-fuzz/artifacts/$target
mkdir -p "$corpus" "$artifacts"
args=(-max_total_time="$seconds" -timeout=10 -rss_limit_mb=2048 -max_len=16384 -print_final_stats=1
  -artifact_prefix="$artifacts/")
[[ -f fuzz/$target.dict ]] && args+=(-dict="fuzz/$target.dict")
dirs=("$corpus")
[[ -d fuzz/seeds/$target ]] && dirs+=("fuzz/seeds/$target")

echo "fuzz.sh: running $target for ${seconds}s (corpus $corpus, crashes to $artifacts/)"
status=0
"build-fuzz/fuzz/$target" "${args[@]}" "${dirs[@]}" || status=$?
if (( status != 0 )); then
  echo "fuzz.sh: $target FAILED (exit $status); reproduce with build-fuzz/fuzz/$target $artifacts/<file>" >&2
  exit "$status"
fi
echo "fuzz.sh: $target ran ${seconds}s without a crash"
