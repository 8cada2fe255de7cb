#!/usr/bin/env bash
# Installs the build into a temporary prefix, then builds the program in
# consumer/ against it twice, as users would: with CMake (find_package) and
# with pkg-config; each must build, run and print "genus 2 closed 1 vdb 1"
# ("genus 2 closed 1" where holefill was built without OpenVDB).
# Usage: tests/install/run.sh BUILD_DIR
set -euo pipefail
build=$(cd "$1" && pwd)
here=$(cd "$(dirname "$0")" && pwd)
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT

cmake --install "$build" --prefix "$work/prefix" > "$work/install.log"
for header in core/core.h volume/volume.h pipeline/pipeline.h; do
  test -f "$work/prefix/include/holefill/$header" || { echo "not installed: include/holefill/$header"; exit 1; }
done
# The installed headers include each other as holefill/...: nothing else
# needs to be on the include path.
if grep -rn '#include "\(core\|volume\|mesh\|pipeline\)/' "$work/prefix/include/holefill"; then
  echo "installed headers still include without the holefill/ prefix"; exit 1
fi
test -x "$work/prefix/bin/holefill"
"$work/prefix/bin/holefill" --version

# The bash completion completes command names and a command's flags from
# the installed binary's own --help.
completion="$work/prefix/share/bash-completion/completions/holefill"
test -f "$completion"
complete_words() {  # complete_words WORD... : what TAB offers after them
  bash -c 'source "$1"; shift; COMP_WORDS=("$@"); COMP_CWORD=$(($# - 1)); _holefill; printf "%s\n" "${COMPREPLY[@]}"' \
    _ "$completion" "$@"
}
[ "$(complete_words "$work/prefix/bin/holefill" recons)" = "reconstruct" ] || { echo "completion: no reconstruct"; exit 1; }
complete_words "$work/prefix/bin/holefill" reconstruct --vox | grep -qx -- "--voxel" || { echo "completion: no --voxel"; exit 1; }
complete_words "$work/prefix/bin/holefill" merge --carve | grep -qx -- "--carve-margin" || { echo "completion: no --carve-margin"; exit 1; }

expected="genus 2 closed 1 vdb 1"
test -f "$work/prefix/include/holefill/vdb/vdb.h" || expected="genus 2 closed 1"
# With OpenVDB, the installed holefill runs export-vdb in the installed
# holefill-vdb beside it.
if [ "$expected" = "genus 2 closed 1 vdb 1" ]; then
  test -x "$work/prefix/bin/holefill-vdb"
  "$work/prefix/bin/holefill" -q synth torus --voxel 0.1 -o "$work/torus.hfv" > /dev/null
  "$work/prefix/bin/holefill" export-vdb "$work/torus.hfv" -o "$work/torus.vdb" > /dev/null
  test -s "$work/torus.vdb"
fi

cmake -S "$here/consumer" -B "$work/cmake-build" -DCMAKE_PREFIX_PATH="$work/prefix" -DCMAKE_BUILD_TYPE=Release \
  > "$work/configure.log"
cmake --build "$work/cmake-build" -j 2 > "$work/build.log"
out=$("$work/cmake-build/consumer")
echo "find_package: $out"
[ "$out" = "$expected" ]

export PKG_CONFIG_PATH="$work/prefix/lib/pkgconfig"
libdir=$(pkg-config --variable=libdir holefill)
test -f "$libdir/libholefill_core.a"
# shellcheck disable=SC2046
g++ -std=c++20 -O1 -o "$work/consumer-pc" "$here/consumer/main.cpp" $(pkg-config --cflags --libs --static holefill)
out=$("$work/consumer-pc")
echo "pkg-config: $out"
[ "$out" = "$expected" ]
