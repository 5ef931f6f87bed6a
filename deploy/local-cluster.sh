#!/usr/bin/env bash
# A local PSS cluster in the foreground (DESIGN.md, "Many machines"), all on 127.0.0.1:
# nats-server with JetStream (its store under D/nats), N `pss serve --nats` replicas of world W
# and nginx on --port in front of them (deploy/nginx.conf with these ports: robot-affine
# consistent hashing, the next replica when one is down, frames with an explicit t cached).
# Replicas listen on PORT+1 .. PORT+N, NATS on PORT+N+1. Writes D/pids/NAME.pid for nats,
# nginx, replica-1 .. replica-N, their output to D/logs/NAME.log, and stops them all on
# SIGINT/SIGTERM. Options after -- go to every `pss serve`. With --foxglove-port F every replica
# also serves Foxglove (pss serve --foxglove-port, on F+1 .. F+N) and nginx proxies F to them.
#
#   deploy/local-cluster.sh [--replicas 3] [--port 8080] [--foxglove-port F] [--dir D] [--world W]
#                           [-- SERVE_OPTIONS]
#
# D defaults to a new directory under /tmp, W to the bundled office; the pss executable is
# $PSS_BINARY, else build/server/pss of this checkout, else the pss on the PATH.
#
# Started in the background of a script (`deploy/local-cluster.sh &` in a non-interactive
# shell), it gets SIGINT ignored from bash, and bash cannot trap a signal ignored when it starts:
# it then runs itself again with SIGINT as usual (env --default-signal, coreutils 8.31 or later),
# so that SIGINT stops it there too. Where env cannot, it says so, and only SIGTERM stops it.
set -euo pipefail
here=$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)
root=$(dirname "$here")

# SIGINT ignored from the start (bit 2 of the kernel's mask of ignored signals): once more
# without that, where env can
sigint_ignored() {
  local mask
  mask=$(awk '/^SigIgn:/ { print $2 }' "/proc/$$/status" 2>/dev/null) || return 1
  [[ -n $mask ]] && ((16#$mask & 2))
}
if [[ -z ${PSS_CLUSTER_SIGINT_RESET:-} ]] && sigint_ignored; then
  if env --default-signal=INT true 2>/dev/null; then
    PSS_CLUSTER_SIGINT_RESET=1 exec env --default-signal=INT bash "${BASH_SOURCE[0]}" "$@"
  fi
  echo "local-cluster.sh: SIGINT is ignored here (started in the background of a script) and" \
    "env cannot restore it: stop this cluster with SIGTERM" >&2
fi
unset PSS_CLUSTER_SIGINT_RESET

die() {
  echo "local-cluster.sh: $*" >&2
  exit 2
}

replicas=3 port=8080 foxglove="" dir="" world=""
serve_options=()
while [[ $# -gt 0 ]]; do
  case $1 in
    --replicas) replicas=${2:?--replicas: expected a number}; shift 2 ;;
    --port) port=${2:?--port: expected a port}; shift 2 ;;
    --foxglove-port) foxglove=${2:?--foxglove-port: expected a port}; shift 2 ;;
    --dir) dir=${2:?--dir: expected a directory}; shift 2 ;;
    --world) world=${2:?--world: expected a world}; shift 2 ;;
    --) shift; serve_options=("$@"); break ;;
    -h|--help) sed -n '2,/^set -euo/p' "${BASH_SOURCE[0]}" | sed '$d; s/^# \{0,1\}//'; exit 0 ;;
    *) die "unknown option '$1' (see --help)" ;;
  esac
done
[[ $replicas =~ ^[0-9]+$ && $replicas -ge 1 && $replicas -le 64 ]] || die "--replicas: expected 1..64"
[[ $port =~ ^[0-9]+$ && $port -ge 1 && $((port + replicas + 1)) -le 65535 ]] ||
  die "--port: expected a port with room for $((replicas + 1)) more after it"
if [[ -n $foxglove ]]; then
  [[ $foxglove =~ ^[0-9]+$ && $foxglove -ge 1 && $((foxglove + replicas)) -le 65535 ]] ||
    die "--foxglove-port: expected a port with room for $replicas more after it"
fi
[[ -n $world ]] || world=$root/models/office/world.json
pss=${PSS_BINARY:-}
[[ -n $pss ]] || { [[ -x $root/build/server/pss ]] && pss=$root/build/server/pss; } || true
[[ -n $pss ]] || pss=$(command -v pss) || die "no pss executable (build it, or set PSS_BINARY)"
PATH=$PATH:/usr/sbin:/sbin  # nginx lives in sbin, which a user's PATH may lack
command -v nats-server >/dev/null || die "nats-server not found (scripts/setup.sh installs it)"
command -v nginx >/dev/null || die "nginx not found (scripts/setup.sh installs it)"
[[ -n $dir ]] || dir=$(mktemp -d /tmp/pss-cluster.XXXXXX)
mkdir -p "$dir"/{pids,logs,nats,nginx/logs,nginx/tmp,nginx/cache}
dir=$(cd "$dir" && pwd)
nats_port=$((port + replicas + 1))

# every process started here, stopped in the reverse order
names=()
stop() {
  trap - INT TERM EXIT
  local i name pid
  for ((i = ${#names[@]} - 1; i >= 0; i--)); do
    name=${names[i]}
    pid=$(cat "$dir/pids/$name.pid" 2>/dev/null) || continue
    kill -TERM "$pid" 2>/dev/null || true
  done
  for name in "${names[@]}"; do
    pid=$(cat "$dir/pids/$name.pid" 2>/dev/null) || continue
    for _ in $(seq 100); do kill -0 "$pid" 2>/dev/null || break; sleep 0.1; done
    kill -KILL "$pid" 2>/dev/null || true
    rm -f "$dir/pids/$name.pid"
  done
  echo "local-cluster.sh: stopped" >&2
}
trap 'stop; exit 0' INT TERM
trap stop EXIT

# waits up to $2 tenths of a second for a TCP port of 127.0.0.1 to take connections
wait_port() {
  for _ in $(seq "$2"); do
    (exec 3<>"/dev/tcp/127.0.0.1/$1") 2>/dev/null && return 0
    sleep 0.1
  done
  return 1
}

start() {  # NAME COMMAND...: in the background, its pid in D/pids/NAME.pid
  local name=$1
  shift
  "$@" >"$dir/logs/$name.log" 2>&1 &
  echo $! >"$dir/pids/$name.pid"
  names+=("$name")
}

# NATS with JetStream, its store in D/nats
cat >"$dir/nats.conf" <<EOF
# written by deploy/local-cluster.sh: one JetStream server for the local cluster
server_name: pss-local
listen: 127.0.0.1:$nats_port
jetstream {
  store_dir: "$dir/nats"
}
EOF
start nats nats-server -c "$dir/nats.conf"
wait_port "$nats_port" 100 || die "nats-server did not start (see $dir/logs/nats.log)"

# the replicas
for k in $(seq "$replicas"); do
  fox=()
  [[ -z $foxglove ]] || fox=(--foxglove-port $((foxglove + k)))
  start "replica-$k" "$pss" serve --world "$world" --port $((port + k)) \
    --nats "nats://127.0.0.1:$nats_port" "${fox[@]}" "${serve_options[@]}"
done
for k in $(seq "$replicas"); do
  wait_port $((port + k)) 600 || die "replica-$k did not start (see $dir/logs/replica-$k.log)"
done

# nginx: deploy/nginx.conf with these replicas and this port (as root, its workers run as root
# too: they write under D, which may be private)
{
  [[ $(id -u) -ne 0 ]] || echo "user root;"
  awk -v port="$port" -v n="$replicas" -v fox="$foxglove" '
    # the Foxglove part: its replicas and its port, or nothing without --foxglove-port
    /# BEGIN Foxglove/ { in_fox = 1 }
    in_fox {
      if (/# END Foxglove/) in_fox = 0
      if (fox == "") next
      if (/^ *server 127\.0\.0\.1:[0-9]+ max_fails/) {
        if (!fox_done) for (k = 1; k <= n; k++)
          printf "        server 127.0.0.1:%d max_fails=1 fail_timeout=2s;\n", fox + k
        fox_done = 1
        next
      }
      if (/^ *listen 127\.0\.0\.1:[0-9]+;/) { printf "        listen 127.0.0.1:%d;\n", fox; next }
      print
      next
    }
    /^ *server 127\.0\.0\.1:[0-9]+ max_fails/ {
      if (!done) for (k = 1; k <= n; k++)
        printf "        server 127.0.0.1:%d max_fails=1 fail_timeout=2s;\n", port + k
      done = 1
      next
    }
    /^ *listen 127\.0\.0\.1:[0-9]+;/ { printf "        listen 127.0.0.1:%d;\n", port; next }
    { print }
  ' "$here/nginx.conf"
} >"$dir/nginx/nginx.conf"
start nginx nginx -p "$dir/nginx" -c "$dir/nginx/nginx.conf" -g "daemon off;"
wait_port "$port" 100 || die "nginx did not start (see $dir/logs/nginx.log)"

fox_note=""
[[ -z $foxglove ]] || fox_note=", Foxglove on ws://127.0.0.1:$foxglove (replicas $((foxglove + 1))..$((foxglove + replicas)))"
echo "local-cluster.sh: http://127.0.0.1:$port/ ($replicas replicas on ports $((port + 1))..$((port + replicas)), nats://127.0.0.1:$nats_port$fox_note), in $dir"
# in the foreground until a signal; a replica that dies leaves the others serving
while true; do
  sleep 1 &
  wait $! || true
done
