#!/usr/bin/env bash
# The two measurements of issue #22 for `caslayout serve`, on a quiet machine:
#  1. API overhead: N requests for one bedroom (generate, UniPC-15, batch 1) through
#     HTTP; per request the client's wall time (curl) beside the pipeline's own time
#     (the answer's timing.pipeline_ms, what `caslayout sample` reports) and the time
#     inside the server (timing.handler_ms); medians at the end. The bound: wall -
#     pipeline <= 10 ms.
#  2. Memory: the server's RSS before and after 200 malformed requests in a row (three
#     rounds), and that it still answers.
# Usage: scripts/serve_measure.sh [N=20] [BIN=build/caslayout]
set -euo pipefail
root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
n="${1:-20}"
bin="${2:-$root/build/caslayout}"
tmp="$(mktemp -d)"
"$bin" serve --models "$root/models/bedroom" --rooms "$root/samples/ssr3dfront/bedroom" --split test \
  --rooms-limit 1 --port 0 --port-file "$tmp/port" --quiet >"$tmp/log" 2>&1 &
pid=$!
trap 'kill "$pid" 2>/dev/null; rm -rf "$tmp"' EXIT
for _ in $(seq 1 300); do [[ -s "$tmp/port" ]] && break; sleep 0.1; done
url="http://127.0.0.1:$(cat "$tmp/port")"
room="$(curl -s "$url/api/rooms" | sed -E 's/.*"id":"([^"]+)".*/\1/')"
num() { sed -E "s/.*\"$1\":([0-9.eE+-]+).*/\1/" "$tmp/r.json"; }
median() { sort -g | awk '{a[NR]=$1} END {print (NR % 2 ? a[(NR+1)/2] : (a[NR/2] + a[NR/2+1]) / 2)}'; }
echo "one bedroom ($room), generate, unipc 15 steps, batch 1; $n requests after 2 warm-up requests"
: >"$tmp/rows"
for i in $(seq -1 "$n"); do
  body="{\"task\": \"generate\", \"models\": \"bedroom\", \"room\": \"$room\", \"seed\": $((i + 100)), \"batch\": 1}"
  wall="$(curl -s -o "$tmp/r.json" -w '%{time_total}' -H 'Content-Type: application/json' -d "$body" "$url/api/sample")"
  ((i <= 0)) && continue
  pipe="$(num pipeline_ms)"
  handler="$(num handler_ms)"
  awk -v w="$wall" -v p="$pipe" -v h="$handler" 'BEGIN {
    printf "wall %8.2f ms  pipeline %8.2f ms  overhead %6.2f ms  (in the server %5.2f ms)\n", w * 1000, p, w * 1000 - p, h - p
    printf "%f %f %f %f\n", w * 1000, p, w * 1000 - p, h - p > "/dev/stderr" }' 2>>"$tmp/rows"
done
for k in 1 2 3 4; do cut -d' ' -f"$k" "$tmp/rows" | median >"$tmp/m$k"; done
printf 'median: wall %.2f ms, pipeline %.2f ms, overhead %.2f ms (in the server %.2f ms); bound 10 ms\n' \
  "$(cat "$tmp/m1")" "$(cat "$tmp/m2")" "$(cat "$tmp/m3")" "$(cat "$tmp/m4")"

rss() { awk '/VmRSS/ {print $2}' "/proc/$pid/status"; }
# Three rounds of 200: the first also starts the connection threads a malformed request
# is the first to use; flat means the later rounds do not grow.
for round in 1 2 3; do
  before="$(rss)"
  bad=0
  for i in $(seq 1 200); do
    code="$(curl -s -o /dev/null -w '%{http_code}' -d "{\"task\": [1, $i" "$url/api/sample")"
    [[ "$code" == 400 ]] && bad=$((bad + 1))
  done
  after="$(rss)"
  echo "round $round: 200 malformed requests, $bad answered 400; RSS $before KiB -> $after KiB"
done
echo "then /api/health: $(curl -s "$url/api/health")"
