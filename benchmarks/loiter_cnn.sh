#!/usr/bin/env bash
# The CNNs on loiter flights (issue: steady turns and orbits, item 4's CNNs), end to end (about
# 10-15 min on a shared 2-core machine): a trim CNN on straight (crab) and coordinated-turn trims
# (input set autopilot_turning, field noise), the windowed CNN on loiter and survey flights (every
# detected piece, field noise), both scored with the classical methods in ONE estimate_wind run on
# the loiter test flights (seed 2, flights 1000..; field noise, noise seed 2: the classical goal
# run's test flights; nothing here is trained or tuned on them), then
# benchmarks/loiter_cnn_result.py: per-orbit RMSE N/E/D against the orbit's mean total wind and a
# paired bootstrap (flights resampled) of each CNN against the best classical method, written to
# ${RESULT:-results/loiter_cnn.json}. Outputs under ${OUT:-runs/loiter_cnn}.
# Sizes: TEST_FLIGHTS (10), TRIMS (12500 straight + 12500 turning), TRAIN_FLIGHTS (20 loiter + 20
# survey, 300 s each), TRIM_EPOCHS (40), EPOCHS (windowed, 15).
set -euo pipefail
OUT=${OUT:-runs/loiter_cnn}
RESULT=${RESULT:-results/loiter_cnn.json}
PY=${PY:-.venv/bin/python}
N=${TEST_FLIGHTS:-10}
TRIMS=${TRIMS:-12500}
NT=${TRAIN_FLIGHTS:-20}
TRIM_EPOCHS=${TRIM_EPOCHS:-40}
EPOCHS=${EPOCHS:-15}
mkdir -p "$OUT"
wind="--wind-random 8 1.5 --turbulence light"
# test flights: those of the classical goal run (seed 2, flights 1000..)
$PY scripts/simulate_flight.py --mission loiter --duration 600 $wind --seed 2 --first-flight 1000 --flights "$N" \
    --out "$OUT/test" --no-progress --overwrite
# trim CNN: straight trims (seed 5) and coordinated turns at -20..20 deg/s (seed 6), the missions'
# airspeed and altitude with a margin
trims="--samples $TRIMS --workers 1 --track-mode uniform --airspeed-range 20 32 --altitude-range 100 300 --no-progress"
$PY scripts/build_dataset.py $trims --seed 5 --lateral crab --out "$OUT/trims_straight.parquet" --overwrite
$PY scripts/build_dataset.py $trims --seed 6 --lateral coordinated --turn-rate-range -20 20 \
    --out "$OUT/trims_turning.parquet" --overwrite
# one table: the turning trims' sample_id moved past the straight ones' (the split is by sample_id)
$PY -c "import polars as pl, sys; a, b = (pl.read_parquet(f) for f in sys.argv[1:3]); \
pl.concat([a, b.with_columns(pl.col('sample_id') + 1_000_000)]).write_parquet(sys.argv[3])" \
    "$OUT/trims_straight.parquet" "$OUT/trims_turning.parquet" "$OUT/trims_mixed.parquet"
$PY scripts/train_cnn.py --data "$OUT/trims_mixed.parquet" --inputs autopilot_turning --noise field \
    --epochs "$TRIM_EPOCHS" --seed 5 --no-figures --no-progress --out "$OUT/trim_cnn"
# windowed CNN: loiter flights (seed 5) and survey flights (seed 6, flights 100..), 300 s each
$PY scripts/simulate_flight.py --mission loiter --duration 300 $wind --rotate-mission --seed 5 --flights "$NT" \
    --out "$OUT/train_loiter" --no-progress --overwrite
$PY scripts/simulate_flight.py --mission survey --duration 300 $wind --rotate-mission --seed 6 --first-flight 100 \
    --flights "$NT" --out "$OUT/train_survey" --no-progress --overwrite
mkdir -p "$OUT/train_all"
for f in "$OUT"/train_loiter/*.parquet "$OUT"/train_survey/*.parquet; do
  ln -sf "../$(basename "$(dirname "$f")")/$(basename "$f")" "$OUT/train_all/$(basename "$f")"
done
$PY scripts/train_flight_cnn.py --flights "$OUT/train_all" --noise field --pieces all --epochs "$EPOCHS" \
    --stride-s 1 --out "$OUT/windowed"
# one estimate_wind run: every classical method and both CNNs on the same pieces and noisy samples
$PY scripts/estimate_wind.py --log "$OUT/test" --noise field --noise-seed 2 \
    --model "$OUT/trim_cnn/model.onnx" --model "$OUT/windowed/model.onnx" --out "$OUT/report"
printf '{"test_flights": %s, "test_seed": 2, "first_test_flight": 1000, "test_noise": "field", "test_noise_seed": 2, "trims_straight": %s, "trims_turning": %s, "trim_seeds": [5, 6], "trim_inputs": "autopilot_turning", "trim_noise": "field", "trim_epochs": %s, "train_flights_loiter": %s, "train_flights_survey": %s, "train_flight_s": 300, "train_seeds": [5, 6], "windowed_noise": "field", "windowed_pieces": "all", "windowed_epochs": %s, "command": "TEST_FLIGHTS=%s TRIMS=%s TRAIN_FLIGHTS=%s TRIM_EPOCHS=%s EPOCHS=%s bash benchmarks/loiter_cnn.sh"}\n' \
    "$N" "$TRIMS" "$TRIMS" "$TRIM_EPOCHS" "$NT" "$NT" "$EPOCHS" "$N" "$TRIMS" "$NT" "$TRIM_EPOCHS" "$EPOCHS" \
    > "$OUT/run.json"
$PY benchmarks/loiter_cnn_result.py "$OUT/report" --run "$OUT/run.json" --out "$RESULT"
