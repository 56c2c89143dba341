#!/usr/bin/env bash
# Runs every cargo-fuzz target of pedirl for a bounded time, one after the
# other on one core, and prints executions and crashes per target.
#
#   fuzz/run.sh [SECONDS]        # default 60 s per target
#   FUZZ_TARGETS="scenario qfunction" fuzz/run.sh 30
#   FUZZ_SKIP_SEEDS=1 fuzz/run.sh 120  # continue on the corpus of an earlier run
#
# Needs the nightly toolchain and cargo-fuzz (`cargo install cargo-fuzz`).
# Seeds come from tests/fixtures (including the regression inputs in
# tests/fixtures/fuzz/), from small files generated here with the release
# binary, and from the first lines of the HERMES files when
# PEDIRL_HERMES_DIR is set (copied into fuzz/corpus/ only, which git ignores:
# HERMES data must not enter the repository). Crash inputs land in
# fuzz/artifacts/<target>/; see docs/robustness.md for what to do with them.
set -euo pipefail

SECS="${1:-60}"
FUZZ_DIR="$(cd "$(dirname "$0")" && pwd)"
ROOT="$(dirname "$FUZZ_DIR")"
TARGETS="${FUZZ_TARGETS:-import_juelich import_csv import_eth import_mcap scenario scenario_time resample replay qfunction checkpoint}"
# Memory and time limits per input: a slow or hungry input is a finding.
RSS_LIMIT_MB=2048
TIMEOUT_S=10
PEDIRL="$ROOT/target/release/pedirl"
GEN="$FUZZ_DIR/corpus/.generated"

cd "$ROOT"

seed() { # seed TARGET FILE...
    local dir="$FUZZ_DIR/corpus/$1"
    shift
    mkdir -p "$dir"
    for f in "$@"; do
        [ -f "$f" ] && cp "$f" "$dir/seed-$(basename "$f")"
    done
    return 0
}

generate_seeds() {
    # The release binary generates the MCAP, Q and checkpoint seeds.
    cargo build --release --quiet
    rm -rf "$GEN" && mkdir -p "$GEN"
    local fx="$ROOT/tests/fixtures"
    seed import_juelich "$fx"/import/*.txt
    seed import_eth "$fx"/import/eth_*.txt "$fx"/import/*.txt
    seed import_csv "$fx"/import/*.csv
    seed scenario "$fx"/scenarios/*.toml "$ROOT"/assets/*.toml
    for t in $TARGETS; do
        [ -d "$fx/fuzz/$t" ] && seed "$t" "$fx/fuzz/$t"/*
    done
    if [ -n "${PEDIRL_HERMES_DIR:-}" ] && [ -d "$PEDIRL_HERMES_DIR" ]; then
        for f in "$PEDIRL_HERMES_DIR"/*.txt; do
            [ -f "$f" ] || continue
            head -n 300 "$f" > "$GEN/hermes-$(basename "$f")"
            seed import_juelich "$GEN/hermes-$(basename "$f")"
        done
    fi

    # MCAP: a synthetic set and an imported one.
    "$PEDIRL" demos synth --walkers 3 --out "$GEN/synth.mcap" > /dev/null
    "$PEDIRL" import --format juelich "$fx/import/juelich_good.txt" --out "$GEN/juelich.mcap" > /dev/null
    seed import_mcap "$GEN/synth.mcap" "$GEN/juelich.mcap"

    # q.bin of a tiny table (the default one is 42 MB, far too big a seed).
    sed 's/^table_rows = .*/table_rows = 64/' "$fx/scenarios/open.toml" > "$GEN/tiny.toml"
    "$PEDIRL" train --scenario "$GEN/tiny.toml" --episodes 2 --eval-episodes 1 --out "$GEN/tiny-train" > /dev/null 2>&1
    cp "$GEN/tiny-train/q.bin" "$GEN/tiny-q.bin"
    seed qfunction "$GEN/tiny-q.bin"

    # An IRL checkpoint state of the default maze: start a short run and
    # take checkpoint.json as soon as its first checkpoint is in place.
    if echo "$TARGETS" | grep -qw checkpoint; then
        "$PEDIRL" train --episodes 50 --eval-episodes 1 --out "$GEN/baseline" > /dev/null 2>&1
        "$PEDIRL" irl --iterations 3 --first-episodes 50 --episodes 20 --rollouts 4 --prototypes 8 \
            --compare-rollouts 2 --baseline "$GEN/baseline" --out "$GEN/irl" > /dev/null 2>&1 &
        local pid=$!
        for _ in $(seq 1 600); do
            [ -f "$GEN/irl/checkpoint.json" ] && break
            sleep 0.1
        done
        cp "$GEN/irl/checkpoint.json" "$GEN/checkpoint.json" 2> /dev/null || true
        kill -KILL "$pid" 2> /dev/null || true
        wait "$pid" 2> /dev/null || true
        seed checkpoint "$GEN/checkpoint.json"
    fi
}

# FUZZ_SKIP_SEEDS=1 keeps the corpus of an earlier run without regenerating.
[ "${FUZZ_SKIP_SEEDS:-0}" = 1 ] || generate_seeds
cd "$FUZZ_DIR"
cargo +nightly fuzz build --sanitizer none 2>&1 | tail -n 1

printf '\n%-16s %12s %8s  %s\n' target executions crashes artifacts
total_crashes=0
for t in $TARGETS; do
    mkdir -p "corpus/$t" "artifacts/$t"
    log="artifacts/$t.log"
    find "artifacts/$t" -type f | sort > "$log.before"
    # One process (no -jobs/-fork): one core of the shared machine.
    # scenario_time grows scenarios of thousands of segments: longer inputs
    # from the start (libFuzzer would otherwise raise the length slowly).
    extra=()
    [ "$t" = scenario_time ] && extra=(-max_len=65536 -len_control=0)
    cargo +nightly fuzz run --sanitizer none "$t" "corpus/$t" -- \
        -max_total_time="$SECS" "${extra[@]}" -rss_limit_mb="$RSS_LIMIT_MB" -timeout="$TIMEOUT_S" \
        -print_final_stats=1 > "$log" 2>&1 || true
    execs=$(grep -o 'stat::number_of_executed_units: [0-9]*' "$log" | awk '{s += $2} END {print s + 0}')
    new=$(find "artifacts/$t" -type f | sort | comm -13 "$log.before" -)
    rm -f "$log.before"
    crashes=$(printf '%s' "$new" | grep -c . || true)
    total_crashes=$((total_crashes + crashes))
    printf '%-16s %12s %8s  %s\n' "$t" "$execs" "$crashes" "$(echo $new)"
done
echo "crashes in total: $total_crashes (inputs in fuzz/artifacts/<target>/, logs in fuzz/artifacts/<target>.log)"
[ "$total_crashes" -eq 0 ]
