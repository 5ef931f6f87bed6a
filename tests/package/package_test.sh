#!/usr/bin/env bash
# The install and the Debian package, from a built tree: tests/package/package_test.sh BUILD_DIR
#  1. `cmake --install BUILD --prefix P`: pss, the bundled models and samples, the unit; the
#     ROS package's node script finds the installed pss; the installed pss finds its own models
#     (a world added only to P is found by name) and serves;
#  2. `cpack -G DEB`: the package's files and its Depends (the runtime libraries pss links);
#     its pss, unpacked elsewhere, renders the bundled office by name.
set -euo pipefail
build=$(cd "$1" && pwd)
tmp=$(mktemp -d)
server=""
stop_server() { if [[ -n "$server" ]]; then kill -TERM "$server" 2>/dev/null || true; fi; }
trap 'stop_server; rm -rf "$tmp"' EXIT
fail() { echo "FAIL: $*" >&2; exit 1; }
unset PSS_MODELS_DIR PSS_SAMPLES_DIR

echo "== cmake --install into a temporary prefix"
cmake --install "$build" --prefix "$tmp/prefix" > "$tmp/install.log"
p=$tmp/prefix
for f in bin/pss share/pss/models/office/world.json share/pss/models/office/office.obj \
         share/pss/models/b21/b21.json share/pss/samples/missions/office-delivery.json \
         share/pss/samples/experiment/plot_experiment.py lib/systemd/system/pss.service \
         share/pss/pss.env; do
  [[ -e "$p/$f" ]] || fail "$f not installed"
done
version=$("$p/bin/pss" --version)
[[ "$version" =~ ^pss\ [0-9]+\.[0-9]+\.[0-9]+$ ]] || fail "pss --version printed '$version'"

# the ROS package's node script runs the pss installed with it, with pss on no PATH
bridge_script=$p/share/pss/samples/ros/pss_bridge/scripts/pss_bridge
env -u PSS_BINARY PATH=/usr/bin:/bin "$bridge_script" --help > "$tmp/bridge.txt" ||
  fail "the installed pss_bridge script did not run the installed pss"
grep -q "^usage: pss bridge ros" "$tmp/bridge.txt" || fail "pss_bridge --help: $(cat "$tmp/bridge.txt")"

# a world that exists only in the prefix: found by name, so the installed models are the ones used
cp -r "$p/share/pss/models/office" "$p/share/pss/models/prefix_only"
cd "$tmp"
"$p/bin/pss" render --world prefix_only --pose 2.5,0,0 --width 64 --height 48 --out "$tmp/a.png"
[[ -s "$tmp/a.png" ]] || fail "pss render --world prefix_only wrote nothing"
if "$p/bin/pss" render --world no_such_world --pose 2.5,0,0 --out "$tmp/b.png" 2> "$tmp/err"; then
  fail "an unknown world name was accepted"
fi
grep -q "bundled: .*office, prefix_only" "$tmp/err" || fail "unknown world: $(cat "$tmp/err")"

# the installed pss serves the bundled office with its demo robot
"$p/bin/pss" serve --world office --port 0 --demo > "$tmp/serve.log" 2>&1 &
server=$!
for _ in $(seq 100); do grep -q "on http://" "$tmp/serve.log" && break; sleep 0.1; done
port=$(sed -n 's|.*on http://127.0.0.1:\([0-9]*\)/.*|\1|p' "$tmp/serve.log")
[[ -n "$port" ]] || fail "pss serve did not start: $(cat "$tmp/serve.log")"
python3 - "$port" <<'PY'
import json, sys, time, urllib.request
base = "http://127.0.0.1:%s" % sys.argv[1]
health = json.load(urllib.request.urlopen(base + "/healthz"))
assert health["world"] == "office", health
for _ in range(100):  # the demo robot's first packet
    if json.load(urllib.request.urlopen(base + "/api/v1/robots"))["robots"]:
        break
    time.sleep(0.1)
jpeg = urllib.request.urlopen(base + "/api/v1/robots/demo/frame.jpg?width=64&height=48").read()
assert jpeg[:2] == b"\xff\xd8", jpeg[:16]
assert b"PSS viewer" in urllib.request.urlopen(base + "/").read()
PY
kill -TERM "$server"
wait "$server" || fail "pss serve did not stop cleanly on SIGTERM"
server=

echo "== cpack -G DEB"
(cd "$build" && cpack -G DEB -B "$tmp/deb" > "$tmp/cpack.log") || { cat "$tmp/cpack.log"; fail "cpack"; }
deb=$(ls "$tmp"/deb/pss_*.deb)
[[ "$(basename "$deb")" =~ ^pss_[0-9.]+_amd64\.deb$ ]] || fail "package name $(basename "$deb")"
dpkg-deb -c "$deb" > "$tmp/contents"
for f in ./usr/bin/pss ./usr/share/pss/models/office/world.json ./usr/share/pss/models/b21/b21.obj \
         ./usr/lib/systemd/system/pss.service ./usr/share/pss/samples/missions/office-delivery.json; do
  grep -q " $f\$" "$tmp/contents" || fail "$f not in the package"
done
depends=$(dpkg-deb -f "$deb" Depends)
for lib in libosmesa6 libegl1 libembree3 libassimp5 libpng16-16 libturbojpeg0 libcpp-httplib0.11 \
           libstdc++6 libc6; do
  [[ "$depends" == *"$lib"* ]] || fail "Depends lacks $lib: $depends"
done
echo "Depends: $depends"
# the description as written: no ';' of a CMake list where the lines were joined
description=$(dpkg-deb -f "$deb" Description)
[[ "$description" == *"planner,"*"collision avoidance"* && "$description" != *";"* ]] ||
  fail "Description: $description"
dpkg-deb -x "$deb" "$tmp/root"
"$tmp/root/usr/bin/pss" render --world office --pose 2.5,0,0 --width 64 --height 48 --out "$tmp/c.png"
[[ -s "$tmp/c.png" ]] || fail "the packaged pss did not render"
echo "package_test: passed"
