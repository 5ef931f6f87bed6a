#!/usr/bin/env bash
# The accuracy of PSS on the six CARMEN logs of ../shared/data/carmen at other packet rates than
# the README's main tables (a packet every 6 s): every 3 s and every 10 s, a quarter lost, 6 runs,
# `--ahead 8`, PSS, extrapolation and planner pursuit, PSS with its spread. Writes everything
# under OUT (default out/periods), the summary tables to docs/accuracy/periods.md and each folder's
# full tables to docs/accuracy/periods/. Takes about 3 minutes on 2 idle cores.
set -euo pipefail
# shellcheck source=scripts/results_common.sh
source "$(dirname "${BASH_SOURCE[0]}")/results_common.sh"
out=${1:-$root/out/periods}
mkdir -p "$out"

# written beside the runs, and into docs/accuracy/ only once every run has been made
summary="$out/periods.md"
{
  echo "# PSS at other packet rates"
  echo
  echo "Made by \`scripts/reproduce_periods.sh\` from the code as committed: every CARMEN log"
  echo "imported with a packet every 3 s and every 10 s (a quarter lost, 6 runs, \`--ahead 8\`) and"
  echo "evaluated with PSS (and its spread), extrapolation and planner pursuit. The README's main"
  echo "tables (\`docs/accuracy/summary.md\`) are the same at a packet every 6 s. Every folder's full tables"
  echo "(by gap and by distance, the paired differences, the spread's calibration) are in"
  echo "\`docs/accuracy/periods/<name>-period-<s>/results.md\`."
  for period in 3 10; do
    tables=()
    for log in "$carmen"/*-corrected.log.gz; do
      name=$(basename "$log" -corrected.log.gz)
      echo "== $name, a packet every $period s" >&2
      dir="$out/$name-period-$period"
      rm -rf "${dir:?}"
      "$pss" import carmen "$log" --out "$dir" --runs 6 --period "$period" --loss 0.25 --seed 1 \
        --ahead 8 >/dev/null
      "$pss" evaluate --world "$dir/map.yaml" --runs "$dir" --predictors pss,extrapolation,pursuit \
        --spread --no-plots >/dev/null
      tables+=("$name=$dir")
    done
    echo
    echo "## A packet every $period s"
    echo
    # the summary table only, up to the first blank line (the per-bin tables are in each
    # folder's results.md); awk reads on to the end, so the summariser never writes to a closed pipe
    "$python" "$root/samples/experiment/summarize_results.py" "${tables[@]}" |
      awk 'NF == 0 { done = 1 } !done'
  done
} >"$summary"
cp "$summary" "$root/docs/accuracy/periods.md"
for dir in "$out"/*-period-*/; do
  name=$(basename "$dir")
  mkdir -p "$root/docs/accuracy/periods/$name"
  cp "$dir/results.md" "$root/docs/accuracy/periods/$name/"
done
