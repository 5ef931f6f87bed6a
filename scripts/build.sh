#!/usr/bin/env bash
# Configures and builds PSS into build/ (or $PSS_BUILD_DIR). Extra arguments go to cmake.
# The generator: $PSS_GENERATOR when set (e.g. "Unix Makefiles"), else Ninja when installed, else
# CMake's default.
set -euo pipefail
root=$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)
build=${PSS_BUILD_DIR:-$root/build}
generator=()
if [[ -n "${PSS_GENERATOR:-}" ]]; then
  generator=(-G "$PSS_GENERATOR")
elif command -v ninja >/dev/null 2>&1; then
  generator=(-G Ninja)
fi
if [[ ! -f "$build/CMakeCache.txt" ]]; then
  cmake -S "$root" -B "$build" "${generator[@]}" -DCMAKE_BUILD_TYPE=Release "$@"
elif [[ $# -gt 0 ]]; then
  cmake "$build" "$@"
fi
cmake --build "$build" --parallel "$(nproc)"
