#!/usr/bin/env bash
# The VDA 5050 bridge's figure: a private mosquitto broker, `pss serve` on the office world and
# one `pss bridge vda5050 --trace`, all on loopback; pss_vda5050_load publishes the fleet's
# states and prints the publish -> sync-accepted latencies. Everything is stopped at the end.
#   tests/load/run_vda5050_load.sh [pss_vda5050_load options]   (default: --agvs 1000 --rate 1
#   --duration 30)
set -euo pipefail
root=$(cd "$(dirname "${BASH_SOURCE[0]}")/../.." && pwd)
build=${PSS_BUILD_DIR:-$root/build}
dir=$(mktemp -d)
pids=()
trap 'for p in "${pids[@]}"; do kill "$p" 2>/dev/null || true; wait "$p" 2>/dev/null || true; done; rm -rf "$dir"' EXIT

# a free loopback port
free_port() { python3 -c 'import socket; s=socket.socket(); s.bind(("127.0.0.1",0)); print(s.getsockname()[1])'; }

broker_port=$(free_port)
printf 'listener %s 127.0.0.1\nallow_anonymous true\n' "$broker_port" >"$dir/mosquitto.conf"
mosquitto -c "$dir/mosquitto.conf" 2>"$dir/mosquitto.log" &
pids+=($!)

"$build/server/pss" serve --world "$root/models/office/world.json" --port 0 >"$dir/serve.out" &
pids+=($!)
for _ in $(seq 600); do
  port=$(sed -n 's|.*http://[^ ]*:\([0-9]*\)/.*|\1|p' "$dir/serve.out")
  [[ -n $port ]] && break
  sleep 0.1
done
[[ -n ${port:-} ]] || { echo "run_vda5050_load.sh: the server did not start" >&2; exit 1; }

"$build/server/pss" bridge vda5050 --mqtt "mqtt://127.0.0.1:$broker_port" \
  --server "http://127.0.0.1:$port" --trace --status-every 0 >"$dir/trace.jsonl" 2>"$dir/bridge.log" &
pids+=($!)
for _ in $(seq 100); do
  grep -q 'connected to broker' "$dir/bridge.log" && break
  sleep 0.1
done

args=("$@")
[[ ${#args[@]} -gt 0 ]] || args=(--agvs 1000 --rate 1 --duration 30)
"$build/tests/server/pss_vda5050_load" --mqtt "mqtt://127.0.0.1:$broker_port" \
  --trace "$dir/trace.jsonl" "${args[@]}"
