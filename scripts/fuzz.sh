#!/usr/bin/env bash
# Fuzzes with libFuzzer (Debian's clang, AddressSanitizer and UndefinedBehaviorSanitizer):
#   scripts/fuzz.sh TARGET MINUTES    TARGET: sync, query, ros_map, manifest, carmen, http_framer,
#                                     foxglove, or all (side by side, one per core)
# Builds into build-fuzz/ (or $PSS_FUZZ_BUILD_DIR). Starts from the seeds in
# tests/fuzz/corpus/TARGET; new inputs go to build-fuzz/corpus/TARGET, a crash or sanitizer
# report to build-fuzz/artifacts/TARGET/ (and the run fails). Keep each such input, once fixed,
# in tests/fuzz/corpus/TARGET: every build replays that corpus.
set -euo pipefail
root=$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)
all=(sync query ros_map manifest carmen http_framer foxglove)
if [[ $# -ne 2 ]]; then
  echo "usage: scripts/fuzz.sh TARGET|all MINUTES (TARGET: ${all[*]})" >&2
  exit 2
fi
target=$1
minutes=$2
targets=("${all[@]}")
if [[ "$target" != all ]]; then
  [[ " ${all[*]} " == *" $target "* ]] || { echo "fuzz.sh: no target '$target' (${all[*]})" >&2; exit 2; }
  targets=("$target")
fi
seconds=$(python3 -c "import sys; print(max(1, round(float(sys.argv[1]) * 60)))" "$minutes")

"$root/scripts/setup.sh"
build=${PSS_FUZZ_BUILD_DIR:-$root/build-fuzz}
if [[ ! -f "$build/CMakeCache.txt" ]]; then
  CC=clang-14 CXX=clang++-14 cmake -S "$root" -B "$build" -G Ninja -DCMAKE_BUILD_TYPE=None \
    "-DCMAKE_CXX_FLAGS=-O1 -g1" \
    -DBUILD_TESTING=OFF -DPSS_FUZZ=ON -DPSS_BUILD_BENCHMARKS=OFF
fi
cmake --build "$build" --parallel "$(nproc)" --target "${targets[@]/#/pss_fuzz_}"

export ASAN_OPTIONS=detect_leaks=1:abort_on_error=1
export LSAN_OPTIONS=suppressions=$root/.ci/lsan.supp:print_suppressions=0
export UBSAN_OPTIONS=print_stacktrace=1:halt_on_error=1
export PSS_MODELS_DIR=$root/models
# the targets side by side, as many at once as there are cores (each libFuzzer run is one
# process on one core); each one's output printed when it ends
fuzz_one() {
  local t=$1
  mkdir -p "$build/corpus/$t" "$build/artifacts/$t"
  "$build/tests/fuzz/pss_fuzz_$t" -max_total_time="$seconds" -rss_limit_mb=2048 -timeout=20 \
    -max_len=65536 -print_final_stats=1 -artifact_prefix="$build/artifacts/$t/" \
    "$build/corpus/$t" "$root/tests/fuzz/corpus/$t" >"$build/fuzz-$t.log" 2>&1
}
failed=()
pending=("${targets[@]}")
declare -A running=()
while ((${#pending[@]} > 0 || ${#running[@]} > 0)); do
  while ((${#pending[@]} > 0 && ${#running[@]} < $(nproc))); do
    t=${pending[0]}
    pending=("${pending[@]:1}")
    echo "== fuzz $t for ${seconds} s"
    fuzz_one "$t" &
    running[$!]=$t
  done
  wait -n -p done_pid && status=0 || status=$?
  t=${running[$done_pid]}
  unset "running[$done_pid]"
  echo "== fuzz $t: exit $status"
  cat "$build/fuzz-$t.log"
  ((status == 0)) || failed+=("$t")
done
if ((${#failed[@]} > 0)); then
  echo "fuzz.sh: ${failed[*]} failed (inputs under $build/artifacts/)" >&2
  exit 1
fi
