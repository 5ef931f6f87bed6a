#!/usr/bin/env bash
# The streams' figures (docs/benchmarks.md): serves the bundled office with --max-streams 33, then
# 32 MJPEG viewers (8 on each of 4 driving robots, 640 x 480 follow camera, 10 fps) for 30 s; a
# 33rd client that asks for a stream and stops reading (it must be dropped while the 32 stream
# on), and with those 33 open one stream more (a clean 503 expected).
#   scripts/bench_streams.sh [BUILD_DIR] [extra pss_stream_load options]
set -euo pipefail
root=$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)
build=${1:-$root/build}
shift || true
log=$(mktemp)
server=""
trap 'if [[ -n "$server" ]]; then kill -TERM "$server" 2>/dev/null || true; fi; rm -f "$log"' EXIT
"$build/server/pss" serve --world office --port 0 --max-streams 33 > "$log" 2>&1 &
server=$!
for _ in $(seq 100); do grep -q "on http://" "$log" && break; sleep 0.1; done
port=$(sed -n 's|.*on http://127.0.0.1:\([0-9]*\)/.*|\1|p' "$log")
[[ -n "$port" ]] || { cat "$log"; exit 1; }
"$build/tests/server/pss_stream_load" --port "$port" --robots 4 --per-robot 8 --fps 10 \
  --seconds 30 --warmup 3 --width 640 --height 480 --camera follow --check-limit 33 \
  --check-stall 1 "$@"
