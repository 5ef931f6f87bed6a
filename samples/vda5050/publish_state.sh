#!/bin/sh
# Publishes the sample AGV state (state.json, beside this script) on an MQTT broker as Acme's
# AGV-0042 would, stamped now: its timestamp becomes the current time, so that PSS shows a robot
# that has just sent and drives on from there. (state.json's own timestamp, from 2024, is a robot
# silent for years: PSS shows it with a since_sync of years, held where its prediction ends,
# "clamped".) The options go to mosquitto_pub: -h HOST, -p PORT, -u USER -P PASSWORD, ...
#
#   samples/vda5050/publish_state.sh -h broker
set -eu
here=$(dirname "$(readlink -f "$0")")
now=$(date -u +%Y-%m-%dT%H:%M:%S.%3NZ)
sed "s/\"timestamp\": \"[^\"]*\"/\"timestamp\": \"$now\"/" "$here/state.json" |
  mosquitto_pub -t uagv/v2/Acme/AGV-0042/state -s "$@"
