#!/usr/bin/env bash
# Sanitizer builds, run by .ci/run after `make test`:
#   asan  ASan + UBSan build (build-asan/, no benches) running the tests labelled unit and cli
#         (tests/CMakeLists.txt); the dds, browser and slow labels (real-time multi-process runs,
#         Chromium, h5py, the install, the README's commands) run in the Release build.
#   tsan  TSan build (build-tsan/) of the threaded parts: the viewer server, the DDS endpoints
#         the latest-value slots between threads, the episode writer's queues and threads.
# Usage: scripts/sanitize.sh [asan|tsan|all]     (default all)
set -euo pipefail
cd "$(dirname "$0")/.."
mode=${1:-all}
jobs=$(nproc)
scripts/setup.sh >/dev/null  # the packages and web/node_modules the configure step requires
supp="$PWD/scripts/sanitizers"

if [[ $mode == asan || $mode == all ]]; then
  echo "== sanitize: ASan + UBSan (build-asan)"
  [[ -f build-asan/build.ninja ]] || cmake -S . -B build-asan -G Ninja -DCMAKE_BUILD_TYPE=RelWithDebInfo \
    -DCMAKE_CXX_FLAGS_RELWITHDEBINFO="-O1 -g1" -DULNA_SANITIZE=address,undefined -DULNA_BUILD_BENCH=OFF -DULNA_SLOW_TESTS=OFF >/dev/null
  cmake --build build-asan -j "$jobs"
  export ASAN_OPTIONS="detect_leaks=1:abort_on_error=1:strict_string_checks=1:detect_stack_use_after_return=1"
  export LSAN_OPTIONS="suppressions=$supp/lsan.supp:print_suppressions=0"
  export UBSAN_OPTIONS="print_stacktrace=1:halt_on_error=1:suppressions=$supp/ubsan.supp"
  # the dds, browser and slow labels (docs_examples alone is 400 s under ASan) run in the Release
  # suite only; the code their commands reach is run here by the unit and CLI tests
  labels='^(unit|cli)$'
  # (the signal tests that stop a DDS node delete its writers: Fast DDS's deletion below)
  dds='^(DdsLoopback\.|RobotNode\.|GeometryNode\.|CommandAuth|Unitree|Signals\.A(Robot|Control|Recorder)Node|bench_dds_smoke)'
  ctest --test-dir build-asan --output-on-failure -j "$jobs" -L "$labels" -E "$dds"
  # Fast DDS 2.9 deletes its own StatisticsReaderImpl through a base of another size
  # (new-delete-type-mismatch inside libfastrtps): that one check is off for the DDS tests
  ASAN_OPTIONS="$ASAN_OPTIONS:new_delete_type_mismatch=0" ctest --test-dir build-asan --output-on-failure -j "$jobs" -L "$labels" -R "$dds"
fi

if [[ $mode == tsan || $mode == all ]]; then
  echo "== sanitize: TSan (build-tsan): viewer server, DDS endpoints, latest-value slots"
  [[ -f build-tsan/build.ninja ]] || cmake -S . -B build-tsan -G Ninja -DCMAKE_BUILD_TYPE=RelWithDebInfo \
    -DCMAKE_CXX_FLAGS_RELWITHDEBINFO="-O1 -g1" -DULNA_SANITIZE=thread -DULNA_BUILD_BENCH=OFF -DULNA_SLOW_TESTS=OFF >/dev/null
  cmake --build build-tsan -j "$jobs" --target test_viewer_server test_viewer_tls test_control_parts test_dds_loopback test_episode test_xr_input
  export TSAN_OPTIONS="halt_on_error=1:second_deadlock_stack=1:suppressions=$supp/tsan.supp"
  build-tsan/tests/test_viewer_server
  build-tsan/tests/test_viewer_tls
  build-tsan/tests/test_xr_input --gtest_filter='XrSource.*'
  build-tsan/tests/test_control_parts --gtest_filter='LatestValue.*'
  build-tsan/tests/test_dds_loopback
  build-tsan/tests/test_episode --gtest_filter='RowRing.*:EpisodeRecorder.*'
fi
echo "sanitize: $mode clean"
