#!/usr/bin/env bash
# Fuzzes every parser and the command line (fuzz/README.md): installs what it needs (the
# nightly toolchain through rustup, cargo-fuzz from crates.io), builds the targets with ASan,
# runs each in turn for SECONDS (nice, one job), then minimises the corpora and prints each
# target's executions, coverage and findings.
# Usage: scripts/fuzz.sh [SECONDS] [TARGET...]   (default 600 s, every target)
set -euo pipefail
cd "$(dirname "$0")/../fuzz"
secs=${1:-600}
shift $(( $# > 0 ? 1 : 0 ))
targets=${*:-"robot_toml robot_json urdf scenario planner cli_args"}
if ! cargo +nightly --version >/dev/null 2>&1; then
    rustup toolchain install nightly --profile minimal
fi
if ! cargo fuzz --version >/dev/null 2>&1; then
    cargo install cargo-fuzz --locked
fi
cargo +nightly fuzz build -O
rm -f logs/summary.txt
./run_all.sh "$secs" $targets
./minimise.sh $targets
for t in $targets; do
    stats=$(grep -E '^stat::number_of_executed_units|^stat::peak_rss_mb' "logs/$t.log" \
        | tr '\n' ' ')
    cov=$(grep -Eo 'cov: [0-9]+ ft: [0-9]+' "logs/$t.log" | tail -1)
    found=$(ls "artifacts/$t" 2>/dev/null | wc -l)
    echo "$t: ${stats}${cov}; artifacts: $found"
done
