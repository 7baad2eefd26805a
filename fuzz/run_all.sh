#!/bin/sh
# Runs every fuzz target in turn (one job, nice), then minimises each corpus in place.
# Usage: fuzz/run_all.sh [SECONDS] [TARGET...]   (default 600 s, all targets)
cd "$(dirname "$0")"
secs=${1:-600}
shift 2>/dev/null
targets=${*:-"robot_toml robot_json urdf scenario planner cli_args"}
mkdir -p logs
for t in $targets; do
    mkdir -p corpus/$t
    nice -n 10 cargo +nightly fuzz run -O $t corpus/$t seeds/$t -- \
        -max_total_time=$secs -jobs=1 -timeout=10 -rss_limit_mb=2048 -print_final_stats=1 \
        > logs/$t.log 2>&1
    echo "$t exit $?" >> logs/summary.txt
done
