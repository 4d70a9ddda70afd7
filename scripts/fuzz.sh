#!/usr/bin/env bash
# Builds the libFuzzer targets (fuzz/, clang with ASan + UBSan) and runs each for a bounded
# time on its seed corpus (fuzz/corpus/<target>/). A crash, a hang over 10 s, an allocation
# over 2 GB or a sanitizer report fails the run; the input that did it is kept in
# build-fuzz/artifacts/ and printed. One target per core runs at a time.
# Usage: scripts/fuzz.sh [SECONDS_PER_TARGET] [TARGET...]     (default 30 s, every target)
#        make fuzz                                           (300 s each)
set -euo pipefail
cd "$(dirname "$0")/.."
seconds=${1:-30}
shift || true
build=${ULNA_FUZZ_BUILD:-build-fuzz}
scripts/setup.sh >/dev/null  # clang-14 and libclang-rt-14-dev among the packages
cxx=${CXX_FUZZ:-$(command -v clang++-14 || command -v clang++ || true)}
cc=${CC_FUZZ:-$(command -v clang-14 || command -v clang || true)}
if [[ -z "$cxx" ]]; then
  echo "fuzz: no clang++ (apt-get install clang-14 libclang-rt-14-dev; scripts/setup.sh does)" >&2
  exit 1
fi
if [[ ! -f "$build/build.ninja" ]]; then
  cmake -S . -B "$build" -G Ninja -DCMAKE_BUILD_TYPE=RelWithDebInfo -DCMAKE_CXX_COMPILER="$cxx" -DCMAKE_C_COMPILER="$cc" \
    -DULNA_FUZZ=ON -DULNA_BUILD_APPS=OFF -DULNA_BUILD_TESTS=OFF -DULNA_BUILD_BENCH=OFF -DULNA_REQUIRE_ALL=OFF >/dev/null
fi
cmake --build "$build" --target ulna_fuzzers -j "$(nproc)"
targets=("$@")
if [[ ${#targets[@]} -eq 0 ]]; then
  for f in "$build"/fuzz/fuzz_*; do targets+=("$(basename "$f")"); done
fi
mkdir -p "$build/artifacts"
# one target per core at a time: each is one process, so the run takes seconds x targets / cores
run_one() {
  local t=$1 work="$build/corpus/$1" seeds="fuzz/corpus/$1"
  mkdir -p "$work"
  [[ -d "$seeds" ]] || seeds=""
  if "$build/fuzz/$t" "$work" $seeds -max_total_time="$seconds" -timeout=10 -rss_limit_mb=2048 -max_len=65536 \
      -artifact_prefix="$build/artifacts/$t-" -print_final_stats=1 >"$build/$t.log" 2>&1; then
    echo ok >"$build/$t.status"
  else
    echo failed >"$build/$t.status"
  fi
}
jobs=$(nproc)
running=0
for t in "${targets[@]}"; do
  echo "== fuzz: $t for ${seconds} s"
  rm -f "$build/$t.status"
  run_one "$t" &
  if (( ++running >= jobs )); then wait -n || true; (( running-- )) || true; fi
done
wait
failed=()
for t in "${targets[@]}"; do
  if [[ "$(cat "$build/$t.status" 2>/dev/null)" != ok ]]; then
    failed+=("$t")
    echo "== fuzz: $t FAILED"
    tail -n 40 "$build/$t.log"
    ls "$build/artifacts/$t-"* 2>/dev/null || true
  else
    echo "$t: $(grep -E "^stat::number_of_executed_units|^stat::peak_rss_mb|cov: " "$build/$t.log" | tail -n 3 | tr '\n' ' ')"
  fi
done
if [[ ${#failed[@]} -gt 0 ]]; then
  echo "fuzz: FAILED: ${failed[*]}" >&2
  exit 1
fi
echo "fuzz: ${#targets[@]} targets, ${seconds} s each, $jobs at a time, no failure"
