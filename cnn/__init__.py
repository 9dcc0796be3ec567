"""The paper's 1-D CNN wind estimator (Dwivedi, Shin, Tsourdos, Table 2).

Modules (import them directly; this package file stays light so that prediction with an
ONNX model needs neither torch nor matplotlib):

- :mod:`cnn.columns`  -- input/output column names, in the paper's order
- :mod:`cnn.data`     -- reading and validating trim tables (polars), split by ``sample_id``
- :mod:`cnn.model`    -- Table 2 as a pure ``nn.Module`` configured by a dataclass (and an MLP option)
- :mod:`cnn.metrics`  -- RMSE / MAE in m/s per component; the paper's Table 3
- :mod:`cnn.baselines`-- training-mean and ordinary-least-squares baselines
- :mod:`cnn.train`    -- ``wf-train-cnn`` (training, evaluation, figures, export)
- :mod:`cnn.export`   -- ONNX and TorchScript export / loading
- :mod:`cnn.predict`  -- ``wf-predict-wind``
- :mod:`cnn.synthetic`-- a synthetic trim table with a known wind function (tests, benchmark)

May import: torch, onnx/onnxruntime and `wind_factory` (datasets, sensors, the classical
baselines). Never `evaluation` or `shift`.
"""
from cnn.columns import COMPONENTS, INPUT_COLUMNS, OUTPUT_COLUMNS, PREDICTION_COLUMNS

__all__ = ["COMPONENTS", "INPUT_COLUMNS", "OUTPUT_COLUMNS", "PREDICTION_COLUMNS"]
