#!/usr/bin/env bash
# Reproduces the accuracy tables of the README and docs/accuracy/summary.md: every CARMEN log of
# ../shared/data/carmen imported and evaluated (6 runs, a packet every 6 s, a quarter lost, goals
# the next stop or the path 8 m on), and the office and institute experiments (20 runs, a packet
# every 6 s, a fifth lost) without and with a navigation mismatch of 0.2; PSS, extrapolation and
# planner pursuit, PSS with its spread. Writes everything under OUT (default out/results) and
# copies the tables and plots into docs/accuracy/. Takes about 3 minutes on 2 idle cores.
set -euo pipefail
# shellcheck source=scripts/results_common.sh
source "$(dirname "${BASH_SOURCE[0]}")/results_common.sh"
out=${1:-$root/out/results}
mkdir -p "$out"
predictors=(--predictors "pss,extrapolation,pursuit" --spread)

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
echo "docs/accuracy/summary.md, docs/accuracy/results/ and docs/accuracy/experiment/ written" >&2
