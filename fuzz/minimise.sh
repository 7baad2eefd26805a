#!/bin/sh
# Minimises fuzz/corpus/<target> in place to a set cover of its edge coverage (libFuzzer
# -merge=1 -set_cover_merge=1 -use_counters=0: every covered edge kept, hit-count
# variants dropped), which keeps the committed corpus small. Run after fuzz/run_all.sh
# (the targets must be built: cargo +nightly fuzz build -O).
# Usage: fuzz/minimise.sh [TARGET...]
cd "$(dirname "$0")"
targets=${*:-"robot_toml robot_json urdf scenario planner cli_args"}
for t in $targets; do
    tmp=$(mktemp -d)
    nice -n 10 target/x86_64-unknown-linux-gnu/release/$t -merge=1 -set_cover_merge=1 \
        -use_counters=0 "$tmp" corpus/$t seeds/$t > logs/minimise_$t.log 2>&1 || exit 1
    rm -rf corpus/$t && mv "$tmp" corpus/$t
    echo "$t: $(ls corpus/$t | wc -l) files, $(du -sk corpus/$t | cut -f1) KiB"
done
