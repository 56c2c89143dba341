#!/bin/sh
# Imports a real recording into its scenario and runs the whole study on it
# (docs/replay.md, "Running the study on every recording").
#
#   docs/recordings.sh NAME [pedirl run flags ...]
#   docs/recordings.sh NAME crossval [pedirl crossval flags ...]
#   docs/recordings.sh NAME jupedsim
#   docs/recordings.sh list
#
# NAME is one of the seven recordings below, or one of the opposite flows
# of the three bi-directional ones (bo-050-opp, bo-075-opp, boa-opp) and of
# the ETH scene (eth-univ-out); the flags after it go to
# `pedirl run` (e.g. --full, --seed 1), or with `crossval` to
# `pedirl crossval` (k-fold cross-validation, e.g. --folds 5). With
# `jupedsim` it runs JuPedSim's
# CollisionFreeSpeedModel and AnticipationVelocityModel, each with the
# default and the real walkers' desired speeds, in the scenario's walkable
# area from the selected walkers' first positions
# (tests/peer/jupedsim_hermes_bo.py, docs/ecosystem.md) and compares each
# with the real traces: runs/jupedsim-NAME/MODEL-SPEED.json, with the
# Python (3.11 or newer: it reads the scenario with tomllib) in
# $PEDIRL_JUPEDSIM_PYTHON (default python3) that has jupedsim
# and pedpy. Runs from any directory: the
# scenarios are the shipped ones, by name. The data is read from
# $PEDIRL_HERMES_DIR (default ../shared/data/hermes beside the repository)
# and $PEDIRL_ETH_DIR (default ../shared/data/eth-univ); $PEDIRL (default
# the repository's target/release/pedirl) is the binary. Writes, in the
# working directory, runs/NAME.mcap (the imported traces),
# runs/replay-NAME/ (the replay check) and runs/study-NAME/ (or
# runs/crossval-NAME/ or runs/jupedsim-NAME/).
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
bo-050-opp juelich $HERMES/bo-360-050-050.txt hermes-bo-opposite
bo-075-opp juelich $HERMES/bo-360-075-075.txt hermes-bo-075-opposite
boa-opp juelich $HERMES/boa-300-050-070.txt hermes-boa-opposite
eth-univ-out eth $ETH/obsmat.txt eth-univ-out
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
if [ "${1:-}" = jupedsim ]; then
	# The HERMES runs last under a minute, the ETH scene's walkers enter
	# over about 13 minutes.
	# The ETH annotation's times lie on a 15 fps grid (frame numbers over
	# 15), which PedPy's text format needs spelt out.
	case $format in
	eth) max_seconds=900 rate="--frame-rate 15" ;;
	*) max_seconds=120 rate="" ;;
	esac
	python=${PEDIRL_JUPEDSIM_PYTHON:-python3}
	out=runs/jupedsim-$name
	mkdir -p "$out"
	"$PEDIRL" scenario wkt "$scenario" --out "$out/area.wkt"
	# shellcheck disable=SC2086 # the rate is two words or none
	"$PEDIRL" export --format pedpy-txt "runs/$name.mcap" --scenario "$scenario" --selected $rate --out "$out/starts.txt"
	# The goal disc, x y radius, from the shipped scenario file.
	goal=$("$python" -c 'import sys, tomllib; g = tomllib.load(open(sys.argv[1], "rb"))["goal"]; print(*g["center"], g["radius"])' "$REPO/assets/$scenario.toml")
	for model in cfsm avm; do
		for speed in default real; do
			# shellcheck disable=SC2086 # the goal is three words
			"$python" "$REPO/tests/peer/jupedsim_hermes_bo.py" --wkt "$out/area.wkt" --starts "$out/starts.txt" \
				--goal $goal --model "$model" --desired-speed "$speed" --max-seconds "$max_seconds" \
				--out "$out/$model-$speed.sqlite"
			"$PEDIRL" import --format jupedsim-sqlite "$out/$model-$speed.sqlite" --scenario "$scenario" --out "$out/$model-$speed.mcap"
			"$PEDIRL" compare --scenario "$scenario" --real "runs/$name.mcap" --learned "$out/$model-$speed.mcap" --out "$out/$model-$speed.json"
		done
	done
elif [ "${1:-}" = crossval ]; then
	shift
	"$PEDIRL" crossval --scenario "$scenario" --demos "runs/$name.mcap" --out "runs/crossval-$name" "$@"
else
	"$PEDIRL" run --scenario "$scenario" --demos "runs/$name.mcap" --out "runs/study-$name" "$@"
fi
