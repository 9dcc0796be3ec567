"""Export the trained model for use outside Python, and load the exported files.

Both formats take raw SI inputs ``float32 [N, k]``, the k columns named by the metadata's
``input_columns`` in that order (:data:`cnn.columns.INPUT_COLUMNS` for the paper's input
set), and return ``float32 [N, 3]``: wind north, east, down in m/s (``output_columns``).
The standardisation and the estimator's frame rotation (`cnn.framing`) are inside the
graph; the batch axis is dynamic.

- ONNX (``model.onnx``): input ``inputs_si``, output ``wind_ned_mps``; the column names
  and units are in the model's ``metadata_props`` (key ``wind_factory``, JSON). Written
  with torch's TorchScript-based exporter (``dynamo=False``), which needs no package
  beyond ``onnx``.
- TorchScript (``model.pt``): ``torch.jit.load(path)(x)``; the same JSON is stored as the
  extra file ``wind_factory.json``.

torch is imported lazily so that running an ONNX model needs only onnxruntime and numpy.
"""
from __future__ import annotations

import copy
import json
import warnings
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Callable

import numpy as np

from cnn.columns import INPUT_COLUMNS, OUTPUT_COLUMNS

__all__ = [
    "ONNX_INPUT_NAME",
    "ONNX_OUTPUT_NAME",
    "METADATA_KEY",
    "model_metadata",
    "input_columns_of",
    "export_onnx",
    "export_torchscript",
    "onnx_session",
    "ExportedModel",
    "load_exported",
]

ONNX_INPUT_NAME = "inputs_si"
ONNX_OUTPUT_NAME = "wind_ned_mps"
METADATA_KEY = "wind_factory"
TORCHSCRIPT_EXTRA_FILE = "wind_factory.json"
ONNX_OPSET = 17


def input_columns_of(model: Any) -> list[str]:
    """The raw columns a model takes, in order: a `cnn.framing.FramedEstimator` says so;
    a bare network takes the paper's 8."""
    return list(getattr(model, "columns", INPUT_COLUMNS))


def model_metadata(model: Any, extra: dict[str, Any] | None = None) -> dict[str, Any]:
    """What an exported file says about itself: ``input_columns`` and ``output_columns``
    (JSON lists of column names, in order: feed the table's columns by these names), units,
    the frame, the architecture."""
    columns = input_columns_of(model)
    config = getattr(model, "config", None)
    meta = {
        "input_columns": columns,
        "output_columns": list(OUTPUT_COLUMNS),
        "input": f"float32 [N, {len(columns)}], raw SI units (rad, throttle 0-1, m/s, m), "
                 "columns input_columns",
        "output": "float32 [N, 3], wind north, east, down in m/s (NED)",
        "frame": getattr(model, "frame_name", "ned"),
        "feature_columns": list(getattr(model, "feature_columns", columns)),
        "arch": type(getattr(model, "network", model)).__name__,
        "model_args": config.to_dict() if config is not None else None,
    }
    if extra:
        meta.update(extra)
    return meta


def _frozen_copy(model: Any) -> Any:
    import torch

    from cnn.fused import fuse_for_export

    fused = fuse_for_export(model)
    if fused is not None:  # the same function with fewer graph nodes (cnn.fused)
        return fused
    m = copy.deepcopy(model).to(device="cpu", dtype=torch.float32).eval()
    for p in m.parameters():
        p.requires_grad_(False)
    if hasattr(m, "set_matmul_layout"):
        m.set_matmul_layout(True)
    return m


def export_onnx(model: Any, path: str | Path, *, metadata: dict[str, Any] | None = None,
                opset: int = ONNX_OPSET) -> Path:
    """Write ``model`` (a :mod:`cnn.model` module) as ONNX with a dynamic batch axis."""
    import onnx
    import torch

    path = Path(path)
    m = _frozen_copy(model)
    dummy = torch.ones(2, len(input_columns_of(model)), dtype=torch.float32)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")  # the legacy exporter's deprecation notices
        torch.onnx.export(
            m, (dummy,), str(path), dynamo=False, opset_version=opset,
            input_names=[ONNX_INPUT_NAME], output_names=[ONNX_OUTPUT_NAME],
            dynamic_axes={ONNX_INPUT_NAME: {0: "batch"}, ONNX_OUTPUT_NAME: {0: "batch"}},
            do_constant_folding=True,
        )
    proto = onnx.load(str(path))
    entry = proto.metadata_props.add()
    entry.key = METADATA_KEY
    entry.value = json.dumps(metadata if metadata is not None else model_metadata(model))
    proto.doc_string = (f"wind-factory wind estimator: raw SI inputs [N, {len(input_columns_of(model))}] "
                        f"-> wind NED [N, 3] m/s")
    onnx.checker.check_model(proto)
    onnx.save(proto, str(path))
    return path


def export_torchscript(model: Any, path: str | Path, *, metadata: dict[str, Any] | None = None) -> Path:
    """Write ``model`` as a TorchScript archive (scripted)."""
    import torch

    path = Path(path)
    m = _frozen_copy(model)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")  # torch.jit deprecation notices
        scripted = torch.jit.script(m)
        meta = json.dumps(metadata if metadata is not None else model_metadata(model))
        scripted.save(str(path), _extra_files={TORCHSCRIPT_EXTRA_FILE: meta})
    return path


def onnx_session(path: str | Path, *, threads: int = 1):
    """An onnxruntime CPU session tuned for small batches: ``threads`` intra-op threads
    (1 is fastest for batch 1), sequential execution, all graph optimisations."""
    import onnxruntime as ort

    opts = ort.SessionOptions()
    opts.intra_op_num_threads = int(threads)
    opts.inter_op_num_threads = 1
    opts.execution_mode = ort.ExecutionMode.ORT_SEQUENTIAL
    opts.graph_optimization_level = ort.GraphOptimizationLevel.ORT_ENABLE_ALL
    opts.log_severity_level = 3
    return ort.InferenceSession(str(path), sess_options=opts, providers=["CPUExecutionProvider"])


@dataclass
class ExportedModel:
    """An exported model loaded for inference: ``predict(x)`` maps ``[N, 8]`` -> ``[N, 3]``."""

    path: Path
    kind: str  # "onnx" or "torchscript"
    metadata: dict[str, Any]
    _run: Callable[[np.ndarray], np.ndarray]

    @property
    def input_columns(self) -> list[str]:
        return list(self.metadata.get("input_columns", INPUT_COLUMNS))

    @property
    def output_columns(self) -> list[str]:
        return list(self.metadata.get("output_columns", OUTPUT_COLUMNS))

    def predict(self, x: np.ndarray) -> np.ndarray:
        x = np.ascontiguousarray(x, dtype=np.float32)
        if x.ndim != 2 or x.shape[1] != len(self.input_columns):
            raise ValueError(f"expected inputs of shape [N, {len(self.input_columns)}], got {list(x.shape)}")
        return self._run(x)


def load_exported(path: str | Path, *, threads: int = 1) -> ExportedModel:
    """Load ``.onnx`` (onnxruntime, ``threads`` intra-op threads) or ``.pt`` (TorchScript,
    torch's current thread setting) by file suffix."""
    path = Path(path)
    suffix = path.suffix.lower()
    if suffix == ".onnx":
        sess = onnx_session(path, threads=threads)
        raw = sess.get_modelmeta().custom_metadata_map.get(METADATA_KEY)
        meta = json.loads(raw) if raw else {}
        in_name = sess.get_inputs()[0].name
        out_name = sess.get_outputs()[0].name

        def run(x: np.ndarray) -> np.ndarray:
            return sess.run([out_name], {in_name: x})[0]

        return ExportedModel(path, "onnx", meta, run)
    if suffix == ".pt":
        import torch

        files = {TORCHSCRIPT_EXTRA_FILE: ""}
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            module = torch.jit.load(str(path), map_location="cpu", _extra_files=files)
        module.eval()
        raw = files[TORCHSCRIPT_EXTRA_FILE]
        meta = json.loads(raw) if raw else {}

        def run(x: np.ndarray) -> np.ndarray:
            with torch.inference_mode():
                return module(torch.from_numpy(x)).numpy()

        return ExportedModel(path, "torchscript", meta, run)
    raise ValueError(f"{path}: unsupported model type {path.suffix!r} (expected .onnx or .pt)")
