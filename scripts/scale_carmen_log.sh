#!/usr/bin/env bash
# Writes a CARMEN log with every distance scaled by a factor: poses, odometry and laser ranges
# (capped at 81.9 m, a SICK's "no echo"), the times unchanged, so the robot drives that much
# faster through a building that much larger. A large map for measuring the importer and the
# predictor at scale from a log at hand:
#   scripts/scale_carmen_log.sh 6 ../shared/data/carmen/intel-corrected.log.gz /tmp/intel6.log.gz
set -euo pipefail
if [[ $# -ne 3 ]]; then
  echo "usage: $0 FACTOR IN.log[.gz] OUT.log.gz" >&2
  exit 2
fi
factor=$1 in=$2 out=$3
if ! awk -v f="$factor" 'BEGIN { exit !(f + 0 > 0) }'; then
  echo "$0: the factor must be a positive number, got '$factor'" >&2
  exit 2
fi
[[ -r $in ]] || { echo "$0: cannot read $in" >&2; exit 1; }
gzip -dcf -- "$in" | awk -v f="$factor" '
  function s(v) { return sprintf("%.6f", v * f) }
  $1 == "FLASER" || $1 == "RLASER" {
    n = $2
    for (i = 3; i <= n + 2; ++i) { r = $i * f; $i = sprintf("%.3f", r > 81.9 ? 81.9 : r) }
    $(n + 3) = s($(n + 3)); $(n + 4) = s($(n + 4)); $(n + 6) = s($(n + 6)); $(n + 7) = s($(n + 7))
  }
  $1 == "ODOM" { $2 = s($2); $3 = s($3) }
  { print }' | gzip > "$out"
