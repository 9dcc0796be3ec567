#!/usr/bin/env bash
# Issue 20's goal: the loiter goals (benchmarks/loiter_goals.sh) on the same simulated flights
# thinned to 10 Hz (every 5th sample) with every control column dropped, as a user's log would
# come: the same noise (`field`, seeds 1 tuning / 2 test, added by estimate_wind to the thinned
# noise-free logs), the same scoring (evaluation/loiter_goals.py); then each goal figure
# against the 50-Hz one of results/loiter_goals.json (benchmarks/compare_loiter_goals.py).
#   SRC=runs/loiter_goals bash benchmarks/loiter_10hz.sh   # the 50-Hz logs loiter_goals.sh wrote
#                                                          # (SRC/tune, SRC/test, SRC/commands.txt)
#   TEST=N: only the first N test flights (default all of them)
# Writes ${OUT:-runs/loiter_10hz} (git-ignored), results/loiter_goals_10hz.json and
# results/loiter_10hz_comparison.json.
set -euo pipefail
cd "$(dirname "$0")/.."
SRC=${SRC:-runs/loiter_goals}
OUT=${OUT:-runs/loiter_10hz}
PY=${PY:-.venv/bin/python}
TEST=${TEST:-}
mkdir -p "$OUT"
# the commands that made the 50-Hz logs (the flights and their seeds), then this run's
grep simulate_flight "$SRC/commands.txt" > "$OUT/commands.txt"
run() { echo "$*" >> "$OUT/commands.txt"; "$@"; }
run $PY benchmarks/thin_logs.py --log "$SRC/tune" --out "$OUT/tune" --every 5 --overwrite
run $PY benchmarks/thin_logs.py --log "$SRC/test" --out "$OUT/test" --every 5 --overwrite ${TEST:+--flights $TEST}
run $PY scripts/estimate_wind.py --log "$OUT/tune" --noise field --noise-seed 1 --out "$OUT/report_tune"
run $PY scripts/estimate_wind.py --log "$OUT/test" --noise field --noise-seed 2 --out "$OUT/report_test"
echo "$PY -m evaluation.loiter_goals --tune $OUT/report_tune/segments.parquet --test $OUT/report_test/segments.parquet --commands $OUT/commands.txt --out results/loiter_goals_10hz.json" >> "$OUT/commands.txt"
$PY -m evaluation.loiter_goals --tune "$OUT/report_tune/segments.parquet" \
    --test "$OUT/report_test/segments.parquet" --commands "$OUT/commands.txt" \
    --out results/loiter_goals_10hz.json
$PY benchmarks/compare_loiter_goals.py --base results/loiter_goals.json \
    --other results/loiter_goals_10hz.json --out results/loiter_10hz_comparison.json
