#!/usr/bin/env bash
# Wake-up latency of the control loop (`ipamacs rt-check`) against cyclictest (Debian
# rt-tests) at the same interval and priority, one after the other on this machine.
# Issue target: our p99 within 1.5× of cyclictest's, zero missed deadlines at 1 kHz
# on an otherwise idle machine.
#   bench/rt_check_vs_cyclictest.sh [IPAMACS_BINARY] [FREQ_HZ] [DURATION_S]
set -euo pipefail
HERE="$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)"
BIN="${1:-$HERE/../build/release/app/ipamacs}"
FREQ="${2:-1000}"
DURATION="${3:-30}"
out="$("$BIN" rt-check --freq "$FREQ" --duration "$DURATION" --priority 80)"
echo "$out"
ours_p99=$(echo "$out" | sed -n 's/.*p99 \([0-9.]*\) µs, p99\.9.*/\1/p')
missed=$(echo "$out" | sed -n 's/.*deadlines: \([0-9]*\) missed.*/\1/p')
if ! command -v cyclictest > /dev/null; then
  echo "cyclictest not installed (apt-get install rt-tests): no baseline"
  exit 0
fi
interval_us=$((1000000 / FREQ))
loops=$((DURATION * FREQ))
# -h: histogram of latencies in µs (bins of 1 µs up to 10 ms), printed at the end.
hist="$(cyclictest -q -m -p 80 -i "$interval_us" -l "$loops" -h 10000 2>/dev/null)"
read -r ct_p99 ct_max <<< "$(echo "$hist" | awk '
  /^[0-9]/ { n[$1 + 0] = $2 + 0; total += $2 }
  /# Max Latencies/ { max = $4 + 0 }
  END { want = 0.99 * total; seen = 0
        for (b = 0; b <= 10000; b++) { seen += n[b]; if (seen >= want) { print b, max; exit } } }')"
echo "cyclictest, ${interval_us} µs interval, SCHED_FIFO 80, ${loops} loops: p99 ${ct_p99} µs, max ${ct_max} µs"
awk -v ours="$ours_p99" -v ct="$ct_p99" -v missed="$missed" 'BEGIN {
  ratio = ours / (ct > 0 ? ct : 1)
  printf "verdict: rt-check p99 %.1f µs = %.2f× cyclictest (target <= 1.5×): %s; missed deadlines %d (target 0): %s\n",
         ours, ratio, ratio <= 1.5 ? "MET" : "MISSED", missed, missed == 0 ? "MET" : "MISSED" }'
