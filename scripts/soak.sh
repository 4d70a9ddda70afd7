#!/usr/bin/env bash
# The soak: the real-time loop with the live viewer, a viewer client and the recorder, for a
# bounded time on loopback. Reports the process's memory growth after the first minute,
# deadline misses and the run's counts.
# Usage: scripts/soak.sh [SECONDS] [BUILD_DIR]      (default 3600 s, build/)
#   ULNA_SOAK_OUT=DIR keeps the report, the recording and the memory samples there.
set -euo pipefail
cd "$(dirname "$0")/.."
seconds=${1:-3600}
build=${2:-build}
ulna="$build/bin/ulna"
probe="$build/bin/ulna_ws_probe"
for b in "$ulna" "$probe"; do
  [[ -x "$b" ]] || { echo "soak: $b missing (make build)" >&2; exit 1; }
done
out=${ULNA_SOAK_OUT:-$(mktemp -d /tmp/ulna-soak-XXXXXX)}
mkdir -p "$out"
port=$((20000 + RANDOM % 10000))
echo "soak: ${seconds} s of 'ulna run --scenario reach --loop' in real time, viewer on 127.0.0.1:$port, a client, the recorder; output in $out"
"$ulna" run --scenario reach --loop --duration "$seconds" --quiet --exit --serve "127.0.0.1:$port" \
  --record "$out/recording.jsonl" --report "$out/report.json" 2>"$out/run.log" &
pid=$!
trap 'kill $pid 2>/dev/null || true; kill $probe_pid 2>/dev/null || true' EXIT
for _ in $(seq 100); do grep -q "viewer at" "$out/run.log" 2>/dev/null && break; sleep 0.1; done
"$probe" 127.0.0.1 "$port" "$((seconds - 5))" >"$out/probe.json" 2>"$out/probe.log" &
probe_pid=$!
rss() { awk '/VmRSS/ {print $2}' "/proc/$1/status" 2>/dev/null || echo 0; }
start=$(date +%s)
: >"$out/memory.tsv"
while kill -0 "$pid" 2>/dev/null; do
  now=$(( $(date +%s) - start ))
  printf '%d\t%s\n' "$now" "$(rss "$pid")" >>"$out/memory.tsv"
  sleep 10
done
wait "$pid" || { echo "soak: ulna run failed:" >&2; tail -n 20 "$out/run.log" >&2; exit 1; }
wait "$probe_pid" || echo "soak: the viewer client failed: $(cat "$out/probe.log")" >&2
python3 - "$out" <<'PY'
import json, sys
out = sys.argv[1]
rows = [tuple(map(int, l.split())) for l in open(out + '/memory.tsv') if l.strip()]
after = [kb for t, kb in rows if t >= 60]
base = after[0] if after else 0
peak = max(after) if after else 0
r = json.load(open(out + '/report.json'))
probe = json.load(open(out + '/probe.json')) if open(out + '/probe.json').read().strip() else {}
lines = sum(1 for _ in open(out + '/recording.jsonl'))
growth_mb = (peak - base) / 1024.0
print(f"soak: {r['duration_s']:.0f} s, {r['cycles']} cycles, deadline misses {r.get('deadline_misses')} "
      f"({100.0 * r.get('deadline_misses', 0) / max(1, r['cycles']):.2f} %)")
print(f"  memory (VmRSS): {base / 1024:.1f} MB at 60 s, peak after {peak / 1024:.1f} MB: growth {growth_mb:.1f} MB "
      f"({len(rows)} samples every 10 s)")
print(f"  viewer client: {probe.get('state_messages')} state messages ({probe.get('state_rate_hz')} /s), "
      f"{probe.get('frames')} frames ({probe.get('frame_rate_hz')} /s)")
print(f"  recorded lines: {lines}; input samples {r['input']['samples']}, rejected {r['input']['rejected']}, "
      f"safe stops {r['safe_stops']}, NaN commands {r['nan_commands']}, self contacts {r['self_contacts']}")
print(f"  cycle: median {r['cycle_us']['median']:.1f} us, p99 {r['cycle_us']['p99']:.1f} us, max {r['cycle_us']['max']:.0f} us")
json.dump({"seconds": r['duration_s'], "cycles": r['cycles'], "deadline_misses": r.get('deadline_misses'),
           "rss_mb_at_60s": base / 1024, "rss_mb_peak_after_60s": peak / 1024, "growth_mb": growth_mb,
           "probe": probe, "recorded_lines": lines, "safe_stops": r['safe_stops'], "nan_commands": r['nan_commands']},
          open(out + '/soak.json', 'w'), indent=2)
problems = []
if growth_mb > 10.0: problems.append(f"memory grew {growth_mb:.1f} MB (> 10 MB)")
if not probe or probe.get('error'): problems.append("the viewer client did not stay connected")
if r['nan_commands'] or r.get('command_faults'): problems.append("non-finite commands")
if r['self_contacts']: problems.append("self contacts")
for p in problems: print("soak: FAILED: " + p)
sys.exit(1 if problems else 0)
PY
