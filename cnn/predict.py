"""Predict the wind for a table of trims with an exported model.

``wf-predict-wind --model runs/NAME/model.onnx --data PATH --out PATH``

- ``--model``: ``.onnx`` (run with onnxruntime; torch is not imported) or ``.pt``
  (TorchScript);
- ``--data``: Parquet or CSV holding the model's input columns, found by name (the exported
  model's metadata ``input_columns``: the paper's 8, or e.g. the ``autopilot`` set's 12; any
  other columns, and the column order, do not matter); integer and float columns are
  accepted, anything else is an error naming the column; a dataset older than schema
  version 3 gets its ground velocity derived from the body velocity and attitude;
- ``--out``: Parquet, or CSV if it ends in ``.csv``; one row per input row, holding
  ``sample_id`` when the input has it, then ``wind_n_mps_pred``, ``wind_e_mps_pred``,
  ``wind_d_mps_pred`` (float64, m/s). Rows with a missing or non-finite input get NaN
  predictions (counted in a note on stderr).

Errors (missing file, missing columns, wrong dtypes, unknown model type) print one line
and exit with code 2.
"""
from __future__ import annotations

import sys
from collections.abc import Sequence
from pathlib import Path

import numpy as np
import polars as pl

from cnn.columns import ID_COLUMN, INPUT_COLUMNS, PREDICTION_COLUMNS
from cnn.data import DataError, read_table
from wind_factory.cliargs import Parser, command
from wind_factory.errors import InputError

__all__ = ["predict_table", "main"]

PROG = "wf-predict-wind"


def predict_table(model_path: str | Path, data_path: str | Path, *, batch_size: int = 65536,
                  threads: int = 1) -> tuple[pl.DataFrame, int]:
    """Predictions for ``data_path`` as a DataFrame, and the number of rows with a
    non-finite input (predicted as NaN)."""
    from cnn.export import load_exported

    model_path = Path(model_path)
    if not model_path.is_file():
        raise DataError(f"{model_path}: no such model file")
    if model_path.suffix.lower() not in (".onnx", ".pt"):
        raise DataError(f"{model_path}: unsupported model type {model_path.suffix!r} (expected .onnx or .pt)")
    try:
        model = load_exported(model_path, threads=threads)
    except Exception as exc:
        why = str(exc).strip().splitlines()[0] if str(exc).strip() else type(exc).__name__
        raise DataError(f"{model_path}: cannot load model ({why})") from None
    inputs = model.input_columns or list(INPUT_COLUMNS)
    df = read_table(data_path, required={c: "numeric" for c in inputs}, optional=(ID_COLUMN,))
    x = df.select([pl.col(c).cast(pl.Float64) for c in inputs]).to_numpy()
    finite = np.isfinite(x).all(axis=1)
    x32 = np.where(finite[:, None], x, 0.0).astype(np.float32)
    preds = np.empty((x.shape[0], len(PREDICTION_COLUMNS)), dtype=np.float64)
    for start in range(0, x.shape[0], batch_size):
        preds[start:start + batch_size] = model.predict(x32[start:start + batch_size])
    preds[~finite] = np.nan
    columns: dict[str, object] = {}
    if ID_COLUMN in df.columns:
        columns[ID_COLUMN] = df.get_column(ID_COLUMN)
    for i, name in enumerate(PREDICTION_COLUMNS):
        columns[name] = pl.Series(name, preds[:, i], dtype=pl.Float64)
    return pl.DataFrame(columns), int((~finite).sum())


def _write(df: pl.DataFrame, path: Path) -> None:
    path.parent.mkdir(parents=True, exist_ok=True)
    if path.suffix.lower() == ".csv":
        df.write_csv(path)
    else:
        df.write_parquet(path)


@command(PROG)
def main(argv: Sequence[str] | None = None) -> int:
    p = Parser(prog=PROG, description="Predict wind N/E/D (m/s) from trims with an exported "
                                "model (model.onnx or model.pt).")
    p.add_argument("--model", required=True, help="exported model: .onnx (onnxruntime) or .pt (TorchScript)")
    p.add_argument("--data", required=True, help="Parquet or CSV with the model's input columns (by name)")
    p.add_argument("--out", required=True, help="output file: Parquet, or CSV if it ends in .csv")
    p.add_argument("--threads", type=int, default=1, help="onnxruntime intra-op threads (default 1)")
    a = p.parse_args(argv)
    out = Path(a.out)
    if out.suffix.lower() not in (".parquet", ".pq", ".csv"):
        print(f"{PROG}: error: {out}: output must end in .parquet or .csv", file=sys.stderr)
        return 2
    try:
        df, n_bad = predict_table(a.model, a.data, threads=max(1, a.threads))
        _write(df, out)
    except (InputError, OSError) as exc:
        print(f"{PROG}: error: {exc}", file=sys.stderr)
        return 2
    if n_bad:
        print(f"{PROG}: note: {n_bad} rows with missing or non-finite inputs predicted as NaN",
              file=sys.stderr)
    print(f"{PROG}: wrote {df.height} predictions to {out}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
