# shellcheck shell=bash disable=SC2034  # (the variables are for the scripts that source it)
# Sourced by scripts/reproduce_results.sh and scripts/reproduce_periods.sh: the project root, the
# pss binary (PSS_BINARY, or the build's, built if missing), the CARMEN logs (PSS_SHARED_DIR, or
# ../shared) and the Python that summarises the results.
root=$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)
pss=${PSS_BINARY:-$root/build/server/pss}
carmen=${PSS_SHARED_DIR:-$root/../shared}/data/carmen
python=/usr/bin/python3
[[ -x $python ]] || python=python3
[[ -x $pss ]] || "$root/scripts/build.sh"
