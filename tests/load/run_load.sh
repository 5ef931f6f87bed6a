#!/usr/bin/env bash
# The service's load and soak figures: starts `pss serve` on WORLD (any free port), runs pss_load
# against it with the options given, prints pss_load's report and stops the server.
#   tests/load/run_load.sh WORLD [SERVE_OPTIONS --] [pss_load options...]
# e.g. the Willow figure (100 robots, each its own goal, posting at 1 Hz; 16 clients polling
# 640 x 480 frames of 4 of them):
#   tests/load/run_load.sh ../shared/data/willow/willow.yaml --robots 100 --rate 1 \
#     --clients 16 --watched 4 --duration 60 --area 1,1,57,46
# and the soak: the same with --duration 3600 --report 60.
set -euo pipefail
root=$(cd "$(dirname "${BASH_SOURCE[0]}")/../.." && pwd)
build=${PSS_BUILD_DIR:-$root/build}
world=${1:?usage: tests/load/run_load.sh WORLD [SERVE_OPTIONS --] [pss_load options]}
shift
serve_options=()
if [[ " $* " == *" -- "* ]]; then
  while [[ $1 != -- ]]; do serve_options+=("$1"); shift; done
  shift
fi
out=$(mktemp)
"$build/server/pss" serve --world "$world" --port 0 "${serve_options[@]}" >"$out" &
pid=$!
trap 'kill $pid 2>/dev/null; wait $pid 2>/dev/null; rm -f "$out"' EXIT
for _ in $(seq 600); do
  port=$(sed -n 's|.*http://[^ ]*:\([0-9]*\)/.*|\1|p' "$out")
  [[ -n $port ]] && break
  sleep 0.1
done
[[ -n ${port:-} ]] || { echo "run_load.sh: the server did not start" >&2; exit 1; }
"$build/tests/server/pss_load" --port "$port" --pid "$pid" "$@"
