#!/usr/bin/env bash
# Latency across nodes: the four-node loop (scripts/netns-run.sh) on the cross-arms scenario,
# as local processes and, when run as root, in four network namespaces. Prints, per setting,
# tracker sample -> the joint command that used it, and the transport alone (sample stamp ->
# Fast DDS reception at the control node): median and p99 over every sample of the run.
#   scripts/bench-nodes.sh [BUILD_DIR]
set -uo pipefail
here="$(cd "$(dirname "$0")/.." && pwd)"
build="${1:-$here/build}"
out="$(mktemp -d /tmp/ulna-bench-nodes.XXXXXX)"
trap 'rm -rf "$out"' EXIT
printf '%-34s %14s %14s %14s %14s\n' "setting" "cmd median us" "cmd p99 us" "wire median us" "wire p99 us"
row() {  # row NAME ARGS...
  local name="$1"; shift
  "$here/scripts/netns-run.sh" --build "$build" --scenario cross-arms --report "$out/r.json" "$@" 2>"$out/log"
  local rc=$?
  if [[ $rc -eq 77 ]]; then printf '%-34s %s\n' "$name" "skipped: $(grep SKIPPED "$out/log" | sed 's/.*SKIPPED: //')"; return; fi
  if [[ $rc -ne 0 ]]; then printf '%-34s %s\n' "$name" "failed (exit $rc)"; tail -n 5 "$out/log"; return; fi
  "$build/bin/ulna" report "$out/r.json" --latency-row "$name"
}
row "local processes (shared memory)" --local
row "4 namespaces (UDP, veth, bridge)"
row "4 namespaces, 30 ms + 20% loss" --delay 30 --loss 20
