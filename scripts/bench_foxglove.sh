#!/usr/bin/env bash
# The Foxglove server's figures (docs/benchmarks.md): serves the bundled office with
# --foxglove-port, then build/tests/server/pss_foxglove_load: 10 robots posting every 2 s, the
# server's CPU with no Foxglove client for 10 s, then 16 clients (each subscribed as Foxglove's 3D
# panel is: /map, /tf, every robot's scene and pose) at 10 Hz for 30 s.
#   scripts/bench_foxglove.sh [BUILD_DIR] [extra pss_foxglove_load options]
set -euo pipefail
root=$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)
build=${1:-$root/build}
shift || true
log=$(mktemp)
server=""
trap 'if [[ -n "$server" ]]; then kill -TERM "$server" 2>/dev/null || true; fi; rm -f "$log"' EXIT
"$build/server/pss" serve --world office --port 0 --foxglove-port 0 > "$log" 2>&1 &
server=$!
for _ in $(seq 300); do grep -q "on http://" "$log" && break; sleep 0.1; done
port=$(sed -n 's|.*on http://127.0.0.1:\([0-9]*\)/.*|\1|p' "$log")
foxglove=$(sed -n 's|.*Foxglove on ws://127.0.0.1:\([0-9]*\).*|\1|p' "$log")
[[ -n "$port" && -n "$foxglove" ]] || { cat "$log"; exit 1; }
"$build/tests/server/pss_foxglove_load" --http-port "$port" --foxglove-port "$foxglove" \
  --pid "$server" --robots 10 --clients 16 --rate 10 --idle 10 --warmup 3 --seconds 30 "$@"
