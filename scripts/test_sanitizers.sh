#!/usr/bin/env bash
# Builds the tests of the readers and the volume core with AddressSanitizer
# and UndefinedBehaviorSanitizer (gcc) into build-asan/ and runs them: the
# modules that take hostile input (PLY, OBJ/OFF/STL, .conf, .hfv, .vri, raw,
# .vdb) and the run-length volume every operator rests on. OpenVDB itself is
# Debian's uninstrumented library; scripts/lsan.supp names the one leak of
# its own that the .vdb tests provoke. A subset of the suite,
# so that CI stays within its time. Then the Python module's tests
# (tests/python) against an instrumented build of the module, run by
# Debian's uninstrumented python3 -X dev with the sanitizer runtime
# preloaded; leaks are not checked there (the interpreter keeps its own
# objects to the end). Run after scripts/setup.sh.
# Usage: scripts/test_sanitizers.sh
set -euo pipefail
cd "$(dirname "$0")/.."

targets=(core_test io_ply_test io_ply_errors_test io_mesh_test io_mesh_formats_test volume_test scan_conf_test
  ops_test ops_recipe_file_test mesh_topology_test vdb_test)
flags="-fsanitize=address,undefined -fno-sanitize-recover=undefined -fno-omit-frame-pointer"
# -O0 -g1 (line tables only): nothing is optimised away, so the sanitizers
# see every access, and this build (OpenVDB's templates above all) compiles
# in well under half the time of -O2 -g.
cmake -S . -B build-asan -DCMAKE_BUILD_TYPE=Debug -DCMAKE_CXX_FLAGS_DEBUG="-O0 -g1" -DCMAKE_CXX_FLAGS="$flags" \
  -DCMAKE_EXE_LINKER_FLAGS="-fsanitize=address,undefined" -DCMAKE_MODULE_LINKER_FLAGS="-fsanitize=address,undefined" \
  -DHOLEFILL_BUILD_BENCH=OFF -DHOLEFILL_BUILD_PYTHON=ON -DHOLEFILL_WITH_VDB=ON \
  ${HOLEFILL_CMAKE_ARGS:-} >/dev/null
cmake --build build-asan -j "$(nproc)" --target "${targets[@]}" holefill_python
export ASAN_OPTIONS=detect_leaks=1:abort_on_error=1 UBSAN_OPTIONS=print_stacktrace=1
export LSAN_OPTIONS=suppressions=$PWD/scripts/lsan.supp
for t in "${targets[@]}"; do
  binary=$(find build-asan/tests -name "$t" -type f -perm -u+x | head -1)
  echo "sanitizers: $t"
  "$binary" --gtest_brief=1
done
echo "sanitizers: python tests"
# The interpreter is not instrumented, so ASan's runtime must come first
# in the process (LD_PRELOAD), and libstdc++ with it: ASan resolves the
# __cxa_throw it intercepts when it starts, and python3 does not load
# libstdc++, so without it the module's first exception aborts. The module
# brings UBSan's runtime. The Dask tests are left out: their worker
# processes and the holefill binary they start would inherit LD_PRELOAD
# (the suite runs them).
LD_PRELOAD="$(gcc -print-file-name=libasan.so) $(gcc -print-file-name=libstdc++.so.6)" \
  ASAN_OPTIONS=detect_leaks=0:abort_on_error=1 \
  PYTHONPATH=$PWD/build-asan/python HOLEFILL_DATA_DIR=$PWD/data \
  /usr/bin/python3 -X dev -m pytest -q -p no:cacheprovider --ignore=tests/python/test_distributed.py tests/python
