#!/usr/bin/env bash
# Reproduces the accuracy tables of the README and docs/accuracy/summary.md: every CARMEN log of
# ../shared/data/carmen imported and evaluated (6 runs, a packet every 6 s, a quarter lost, goals
# the next stop or the path 8 m on), and the office and institute experiments (20 runs, a packet
# every 6 s, a fifth lost) without and with a navigation mismatch of 0.2; PSS, extrapolation and
# planner pursuit, PSS with its spread; then every intent regime (DESIGN.md: --goals stop, none,
# and stop with --plan 30; waypoint:8 is the tables above) on the six logs and, with a mismatch of
# 0.2, on both buildings, with the oracle beside them, scored by samples/experiment/score_regimes.py
# into docs/accuracy/regimes.md (aces and seattle are the held-out logs: nothing is tuned on them).
# Writes everything under OUT (default out/results) and copies the tables and plots into
# docs/accuracy/. Takes about 25 minutes on 2 idle cores.
set -euo pipefail
# shellcheck source=scripts/results_common.sh
source "$(dirname "${BASH_SOURCE[0]}")/results_common.sh"
out=${1:-$root/out/results}
mkdir -p "$out"
predictors=(--predictors "pss,extrapolation,pursuit,oracle" --spread)
held_out=aces,seattle

tables=()
for log in "$carmen"/*-corrected.log.gz; do
  name=$(basename "$log" -corrected.log.gz)
  echo "== $name" >&2
  rm -rf "${out:?}/$name"
  "$pss" import carmen "$log" --out "$out/$name" --runs 6 --period 6 --loss 0.25 --seed 1 --ahead 8 >/dev/null
  "$pss" evaluate --world "$out/$name/map.yaml" --runs "$out/$name" "${predictors[@]}" >/dev/null
  tables+=("$name=$out/$name")
done
for case in office:office-delivery institute:institute-rounds; do
  world=${case%%:*} mission=${case#*:}
  for mismatch in 0 0.2; do
    echo "== $world, mismatch $mismatch" >&2
    dir="$out/$world-mismatch-$mismatch"
    rm -rf "$dir"
    "$pss" experiment --world "$root/models/$world/world.json" \
      --mission "$root/samples/missions/$mission.json" --runs 20 --period 6 --loss 0.2 --seed 1 \
      --mismatch "$mismatch" "${predictors[@]}" --out "$dir" >/dev/null
    tables+=("$world (mismatch $mismatch)=$dir")
  done
done

# the intent regimes
regimes=("waypoint-8:--goals waypoint:8" "stop:--goals stop" "none:--goals none" "stop-plan-30:--goals stop --plan 30")
scored=()
for log in "$carmen"/*-corrected.log.gz; do
  name=$(basename "$log" -corrected.log.gz)
  scored+=("$name/waypoint-8=$out/$name")
  for regime in "${regimes[@]:1}"; do
    tag=${regime%%:*} args=${regime#*:}
    echo "== $name, $tag" >&2
    dir="$out/regimes/$name-$tag"
    rm -rf "$dir"
    # shellcheck disable=SC2086  # (the regime's options are words)
    "$pss" import carmen "$log" --out "$dir" --runs 6 --period 6 --loss 0.25 --seed 1 $args >/dev/null
    "$pss" evaluate --world "$dir/map.yaml" --runs "$dir" "${predictors[@]}" >/dev/null
    scored+=("$name/$tag=$dir")
  done
done
for case in office:office-delivery institute:institute-rounds; do
  world=${case%%:*} mission=${case#*:}
  for regime in "${regimes[@]}"; do
    tag=${regime%%:*} args=${regime#*:}
    echo "== $world, mismatch 0.2, $tag" >&2
    dir="$out/regimes/$world-mismatch-0.2-$tag"
    rm -rf "$dir"
    # shellcheck disable=SC2086
    "$pss" experiment --world "$root/models/$world/world.json" \
      --mission "$root/samples/missions/$mission.json" --runs 20 --period 6 --loss 0.2 --seed 1 \
      --mismatch 0.2 $args "${predictors[@]}" --out "$dir" >/dev/null
    scored+=("$world (mismatch 0.2)/$tag=$dir")
  done
done
{
  echo "# PSS in every intent regime"
  echo
  echo "Made by \`scripts/reproduce_results.sh\` from the code as committed; the protocol is in"
  echo "[protocol.md](protocol.md#intent-regimes). aces and seattle are held out: chosen before"
  echo "any tuning, nothing is tuned on them."
  echo
  "$python" "$root/samples/experiment/score_regimes.py" --held-out "$held_out" \
    --json "$out/regimes/scores.json" "${scored[@]}"
} >"$root/docs/accuracy/regimes.md"

# docs/accuracy/: the summary, and each folder's tables and gap plot
{
  echo "# Accuracy of PSS on real robots and synthetic buildings"
  echo
  echo "Made by \`scripts/reproduce_results.sh\` from the code as committed. Every folder's full"
  echo "tables (by gap and by distance, the paired differences, the spread's calibration) are in"
  echo "\`docs/accuracy/results/<name>/results.md\`."
  echo
  "$python" "$root/samples/experiment/summarize_results.py" "${tables[@]}"
} >"$root/docs/accuracy/summary.md"
for entry in "${tables[@]}"; do
  dir=${entry#*=}
  name=$(basename "$dir")
  mkdir -p "$root/docs/accuracy/results/$name"
  cp "$dir/results.md" "$root/docs/accuracy/results/$name/"
  [[ -f $dir/displacement_by_gap.png ]] && cp "$dir/displacement_by_gap.png" "$root/docs/accuracy/results/$name/"
done
# the experiment of docs/accuracy/: the office without mismatch, with all its plots
office="$out/office-mismatch-0"
cp "$office"/results.md "$office"/results.json "$office"/*.png "$root/docs/accuracy/experiment/"
echo "docs/accuracy/summary.md, docs/accuracy/regimes.md, docs/accuracy/results/ and docs/accuracy/experiment/ written" >&2
