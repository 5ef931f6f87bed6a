#!/usr/bin/env bash
# The many-machines figures: starts deploy/local-cluster.sh with N replicas of the office on
# free ports, runs pss_load through its nginx (frames and syncs; its options are those given,
# see tests/load/server_load.cpp) and, with --publish S, pss_nats_load against its NATS for S
# seconds (the JetStream publish latency of syncs), prints both reports and stops the cluster.
#   scripts/bench_cluster.sh [--replicas 2] [--render-threads 2] [--publish 20] [-- pss_load options]
# (--render-threads: each replica's render workers)
# e.g. the figures of docs/benchmarks.md ("Many machines"):
#   scripts/bench_cluster.sh --replicas 1 -- --clients 16 --watched 16 --robots 100 --rate 1 --duration 30
#   scripts/bench_cluster.sh --replicas 2 -- --clients 0 --robots 100 --rate 100000 --duration 20
#   scripts/bench_cluster.sh --replicas 1 --publish 20 -- --clients 0 --robots 1 --duration 1
set -euo pipefail
root=$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)
build=${PSS_BUILD_DIR:-$root/build}
replicas=2 publish=0 render_threads=2
while [[ $# -gt 0 ]]; do
  case $1 in
    --replicas) replicas=$2; shift 2 ;;
    --publish) publish=$2; shift 2 ;;
    --render-threads) render_threads=$2; shift 2 ;;
    --) shift; break ;;
    *) echo "bench_cluster.sh: unknown option '$1'" >&2; exit 2 ;;
  esac
done

# a block of free ports: nginx, the replicas, NATS
port=""
for _ in $(seq 50); do
  base=$((20000 + RANDOM % 30000))
  free=1
  for k in $(seq 0 $((replicas + 1))); do
    if (exec 3<>"/dev/tcp/127.0.0.1/$((base + k))") 2>/dev/null; then free=0; break; fi
  done
  if [[ $free == 1 ]]; then port=$base; break; fi
done
[[ -n $port ]] || { echo "bench_cluster.sh: no free ports" >&2; exit 1; }

dir=$(mktemp -d /tmp/pss-bench-cluster.XXXXXX)
out=$dir/cluster.out
PSS_BINARY=$build/server/pss "$root/deploy/local-cluster.sh" --replicas "$replicas" --port "$port" \
  --dir "$dir" -- --render-threads "$render_threads" >"$out" 2>&1 &
cluster=$!
trap 'kill -TERM $cluster 2>/dev/null; wait $cluster 2>/dev/null || true' EXIT
for _ in $(seq 1200); do
  grep -q "local-cluster.sh: http://" "$out" && break
  kill -0 $cluster 2>/dev/null || { cat "$out" >&2; exit 1; }
  sleep 0.1
done
grep -q "local-cluster.sh: http://" "$out" || { echo "bench_cluster.sh: the cluster did not start" >&2; exit 1; }

echo "replicas: $replicas, $render_threads render threads each (load average $(cut -d' ' -f1-3 /proc/loadavg))"
# (the CPU time of nginx's workers is reported beside replica-1's)
nginx_workers=$(pgrep -d, -P "$(cat "$dir/pids/nginx.pid")" || true)
"$build/tests/server/pss_load" --port "$port" --pid "$(cat "$dir/pids/replica-1.pid")" \
  --cpu-pids "$nginx_workers" "$@"
if [[ $publish != 0 ]]; then
  for threads in 1 4; do
    "$build/tests/server/pss_nats_load" --nats "nats://127.0.0.1:$((port + replicas + 1))" \
      --robots 100 --threads "$threads" --duration "$publish"
  done
fi
