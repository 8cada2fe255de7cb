#!/usr/bin/env bash
# The style and lint checks CI runs: every tracked C++ file must be as
# clang-format leaves it (.clang-format), and clang-tidy (.clang-tidy) must
# find nothing in the library's core (the volume, its readers and the
# files module, the cut) and the mesh readers: the code that hostile input
# reaches first. The whole tree takes clang-tidy over 20 minutes on 2 cores;
# run `scripts/lint.sh --all` for that. Needs build/compile_commands.json
# (scripts/setup.sh makes it). Usage: scripts/lint.sh [--all]
set -euo pipefail
cd "$(dirname "$0")/.."
mapfile -t sources < <(git ls-files '*.cpp' '*.h' | grep -v '^web/')
clang-format --dry-run --Werror "${sources[@]}"
echo "lint: clang-format: ${#sources[@]} files clean"
if [ "${1:-}" = "--all" ]; then
  mapfile -t tidy < <(git ls-files 'src/*.cpp' 'apps/*.cpp' 'python/*.cpp')
else
  mapfile -t tidy < <(git ls-files 'src/core/*.cpp' 'src/volume/*.cpp' 'src/io/*.cpp' 'src/fill/fill_mincut.cpp' 'src/fill/flow_grid.cpp')
fi
printf '%s\n' "${tidy[@]}" | xargs -P "$(nproc)" -n 1 clang-tidy -p build --quiet
echo "lint: clang-tidy: ${#tidy[@]} files clean"
