#!/usr/bin/env bash
# Regenerates data/samples/reach_right.jsonl: a right-arm reach and return (4 s at 100 Hz),
# exact robot-arm poses from `ulna fk` (e1 = 0.30 m, e2 = 0.25 m). It starts and ends with
# the arm hanging straight (the straight-elbow singularity).
set -euo pipefail
ulna=${ULNA:-build/bin/ulna}
awk 'BEGIN { pi = atan2(0, -1);
  for (k = 0; k <= 400; ++k) { t = k / 100.0; s = 0.5 * (1 - cos(2 * pi * t / 4));
    printf("{\"t\": %.2f, \"q\": [%.12f, %.12f, %.12f, %.12f, %.12f]}\n", t,
           -1.1 * s, 0.25 * s, 0.35 * s, -1.5 * s, 0.6 * s) } }' |
  "$ulna" fk --upper-arm 0.30 --forearm 0.25 --side right
