#!/bin/sh
# Imports a real recording into its scenario and runs the whole study on it
# (docs/replay.md, "Running the study on every recording").
#
#   docs/recordings.sh NAME [pedirl run flags ...]
#   docs/recordings.sh NAME crossval [pedirl crossval flags ...]
#   docs/recordings.sh list
#
# NAME is one of the seven recordings below; the flags after it go to
# `pedirl run` (e.g. --full, --seed 1), or with `crossval` to
# `pedirl crossval` (k-fold cross-validation, e.g. --folds 5). Runs from any directory: the
# scenarios are the shipped ones, by name. The data is read from
# $PEDIRL_HERMES_DIR (default ../shared/data/hermes beside the repository)
# and $PEDIRL_ETH_DIR (default ../shared/data/eth-univ); $PEDIRL (default
# the repository's target/release/pedirl) is the binary. Writes, in the
# working directory, runs/NAME.mcap (the imported traces),
# runs/replay-NAME/ (the replay check) and runs/study-NAME/ (or
# runs/crossval-NAME/).
set -eu

REPO=$(cd "$(dirname "$0")/.." && pwd)
PEDIRL=${PEDIRL:-$REPO/target/release/pedirl}
HERMES=${PEDIRL_HERMES_DIR:-$REPO/../shared/data/hermes}
ETH=${PEDIRL_ETH_DIR:-$REPO/../shared/data/eth-univ}

# NAME  format  recording  scenario
table() {
	cat <<EOF
uo-050 juelich $HERMES/uo-050-180-180.txt hermes-uo
uo-060 juelich $HERMES/uo-060-180-180.txt hermes-uo-060
uo-100 juelich $HERMES/uo-100-300-300.txt hermes-uo-100
bo-050 juelich $HERMES/bo-360-050-050.txt hermes-bo
bo-075 juelich $HERMES/bo-360-075-075.txt hermes-bo-075
boa juelich $HERMES/boa-300-050-070.txt hermes-boa
eth-univ eth $ETH/obsmat.txt eth-univ
EOF
}

if [ $# -lt 1 ] || [ "$1" = list ]; then
	table
	exit 0
fi
name=$1
shift
row=$(table | awk -v n="$name" '$1 == n')
if [ -z "$row" ]; then
	echo "unknown recording '$name'; one of: $(table | awk '{print $1}' | tr '\n' ' ')" >&2
	exit 2
fi
# shellcheck disable=SC2086 # the row is four words
set -- $row "$@"
format=$2 recording=$3 scenario=$4
shift 4

mkdir -p runs
"$PEDIRL" scenario check "$scenario"
"$PEDIRL" import --format "$format" "$recording" --scenario "$scenario" --out "runs/$name.mcap"
"$PEDIRL" replay --scenario "$scenario" --traces "runs/$name.mcap" --out "runs/replay-$name"
if [ "${1:-}" = crossval ]; then
	shift
	"$PEDIRL" crossval --scenario "$scenario" --demos "runs/$name.mcap" --out "runs/crossval-$name" "$@"
else
	"$PEDIRL" run --scenario "$scenario" --demos "runs/$name.mcap" --out "runs/study-$name" "$@"
fi
