#!/usr/bin/env bash
# Installs what a fresh Debian 12 machine lacks to build, test and run PSS, and the official
# Foxglove WebSocket client (the npm package @foxglove/ws-protocol, pinned by
# tests/foxglove/package-lock.json) into the build tree ($PSS_BUILD_DIR, else build/) for the
# Foxglove tests.
# Idempotent: when every package is present it only checks, which takes a second or two.
set -euo pipefail
root=$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)

packages=(
  # toolchain
  build-essential cmake ninja-build pkg-config git
  # the Debian package (cpack: dpkg-shlibdeps finds its Depends)
  dpkg-dev file
  # world model, ray casting, images
  libeigen3-dev libassimp-dev libembree-dev libpng-dev zlib1g-dev libturbojpeg0-dev
  # off-screen OpenGL: OSMesa and EGL (Mesa's llvmpipe on a CPU), GLSL validation at build time
  libosmesa6-dev libegl-dev libegl-mesa0 libgl1-mesa-dri libgles-dev libgl-dev libgbm-dev glslang-tools
  # service (the Foxglove WebSocket server on Boost.Beast)
  libcpp-httplib-dev nlohmann-json3-dev libboost-dev
  # the bridges: VDA 5050 over MQTT (the broker and its clients for the tests), ROS 1 (roscore
  # for the tests) and rosbags
  libmosquitto-dev mosquitto mosquitto-clients
  libroscpp-dev libgeometry-msgs-dev libnav-msgs-dev libsensor-msgs-dev librosbag-storage-dev ros-core
  rosbash  # rosrun, for the bridge as a ROS package (ros-core only recommends it)
  # many replicas: NATS JetStream (the server for the tests and deploy/local-cluster.sh, the C
  # client) and nginx in front of the replicas (each test and the cluster script start their own)
  nats-server libnats-dev nginx
  # tests and benchmarks
  libgtest-dev libgmock-dev libbenchmark-dev python3
  # fuzzing (scripts/fuzz.sh): clang, its libFuzzer and sanitizer runtimes, llvm-symbolizer
  clang-14 libclang-rt-14-dev llvm-14
  # the experiment's plots
  python3-matplotlib
  # the browser viewer test (headless, driven over the DevTools protocol by node), and npm for the
  # official Foxglove client of the Foxglove tests
  chromium nodejs npm
)

# the Foxglove client, into the build tree (again only when the lock file changed)
install_foxglove_client() {
  local dir=${PSS_BUILD_DIR:-$root/build}/foxglove-client
  local lock=$root/tests/foxglove/package-lock.json
  if [[ -f $dir/node_modules/@foxglove/ws-protocol/package.json ]] && cmp -s "$lock" "$dir/package-lock.json"; then
    return 0
  fi
  echo "setup: installing the Foxglove client (@foxglove/ws-protocol) into $dir" >&2
  mkdir -p "$dir"
  cp "$root/tests/foxglove/package.json" "$lock" "$dir/"
  (cd "$dir" && npm ci --no-audit --no-fund --loglevel=error)
}

missing=()
for p in "${packages[@]}"; do
  # a nodejs that bundles npm (NodeSource's provides and conflicts with Debian's npm) has it
  if [[ $p == npm ]] && command -v npm >/dev/null 2>&1; then continue; fi
  status=$(dpkg-query -W -f='${Status}' "$p" 2>/dev/null || true)
  [[ "$status" == "install ok installed" ]] || missing+=("$p")
done
if [[ ${#missing[@]} -eq 0 ]]; then
  install_foxglove_client
  exit 0
fi

echo "setup: installing ${missing[*]}" >&2
sudo=""
if [[ $(id -u) -ne 0 ]]; then sudo="sudo"; fi
export DEBIAN_FRONTEND=noninteractive
# no daemon is started by the install (nginx and nats-server would take ports 80 and 4222 as
# system services): Debian's maintainer scripts ask policy-rc.d, which says no while it is ours
policy=/usr/sbin/policy-rc.d
if [[ ! -e $policy ]]; then
  printf '#!/bin/sh\nexit 101\n' | $sudo tee "$policy" >/dev/null
  $sudo chmod 755 "$policy"
  trap '$sudo rm -f "$policy"' EXIT
fi
$sudo apt-get update -q
$sudo apt-get install -y -q --no-install-recommends "${missing[@]}"
# and none starts at the next boot either
if [[ -d /run/systemd/system ]]; then
  for unit in nginx nats-server; do
    if [[ " ${missing[*]} " == *" $unit "* ]]; then $sudo systemctl disable --now "$unit" || true; fi
  done
fi
install_foxglove_client
