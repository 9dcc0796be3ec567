"""Exported models (ONNX in onnxruntime, TorchScript in a fresh process) compute what
the eager model computes: raw SI float32 [N, 8] in, wind float32 [N, 3] m/s out."""
from __future__ import annotations

import json
import subprocess
import sys
import textwrap

import numpy as np
import pytest
import torch

from cnn.columns import INPUT_COLUMNS, OUTPUT_COLUMNS
from cnn.export import (
    METADATA_KEY,
    ONNX_INPUT_NAME,
    ONNX_OUTPUT_NAME,
    export_onnx,
    export_torchscript,
    load_exported,
    onnx_session,
)
from cnn.model import build_model
from cnn.synthetic import make_synthetic_trims

TOL_MPS = 1e-5


def _raw_inputs(n: int, seed: int = 0) -> np.ndarray:
    df = make_synthetic_trims(n, seed=seed, failed_fraction=0.0)
    return df.select(INPUT_COLUMNS).to_numpy().astype(np.float32)


@pytest.fixture(scope="module", params=["per-component", "joint"])
def exported(request, tmp_path_factory):
    """A model with realistic standardisation, exported both ways."""
    torch.manual_seed(0)
    model = build_model("cnn", outputs=request.param)
    x = _raw_inputs(2000, seed=1).astype(np.float64)
    model.set_standardization(x.mean(0), x.std(0), [0.5, -1.0, 0.2], [6.0, 4.0, 1.0])
    model.eval()
    out = tmp_path_factory.mktemp(f"export_{request.param}")
    onnx_path = export_onnx(model, out / "model.onnx")
    pt_path = export_torchscript(model, out / "model.pt")
    return model, onnx_path, pt_path


def _eager(model, x: np.ndarray) -> np.ndarray:
    with torch.no_grad():
        return model(torch.from_numpy(x)).numpy()


def test_onnx_matches_eager(exported):
    model, onnx_path, _ = exported
    x = _raw_inputs(1000, seed=2)
    sess = onnx_session(onnx_path)
    (inp,), (out,) = sess.get_inputs(), sess.get_outputs()
    assert inp.name == ONNX_INPUT_NAME and out.name == ONNX_OUTPUT_NAME
    assert inp.type == "tensor(float)" and out.type == "tensor(float)"
    assert inp.shape[1] == 8 and not isinstance(inp.shape[0], int)  # dynamic batch axis
    ref = _eager(model, x)
    for n in (1, 7, 1000):
        y = sess.run(None, {ONNX_INPUT_NAME: x[:n]})[0]
        assert y.dtype == np.float32 and y.shape == (n, 3)
        assert np.abs(y - ref[:n]).max() <= TOL_MPS


def test_onnx_metadata(exported):
    _, onnx_path, _ = exported
    meta = json.loads(onnx_session(onnx_path).get_modelmeta().custom_metadata_map[METADATA_KEY])
    assert meta["input_columns"] == list(INPUT_COLUMNS)
    assert meta["output_columns"] == list(OUTPUT_COLUMNS)


@pytest.mark.slow
def test_torchscript_in_fresh_process(exported, tmp_path):
    model, _, pt_path = exported
    x = _raw_inputs(500, seed=3)
    np.save(tmp_path / "x.npy", x)
    code = textwrap.dedent(f"""
        import json, numpy as np, torch
        files = {{"wind_factory.json": ""}}
        m = torch.jit.load({str(pt_path)!r}, _extra_files=files)
        x = torch.from_numpy(np.load({str(tmp_path / 'x.npy')!r}))
        with torch.no_grad():
            y = m(x)
            y1 = m(x[:1])
        assert y.dtype == torch.float32 and tuple(y.shape) == (x.shape[0], 3)
        np.save({str(tmp_path / 'y.npy')!r}, y.numpy())
        np.save({str(tmp_path / 'y1.npy')!r}, y1.numpy())
        print(json.loads(files["wind_factory.json"])["input_columns"][0])
    """)
    proc = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=120,
                          cwd=str(tmp_path))  # not the repo: the archive must stand alone
    assert proc.returncode == 0, proc.stderr
    assert proc.stdout.strip() == INPUT_COLUMNS[0]
    ref = _eager(model, x)
    assert np.abs(np.load(tmp_path / "y.npy") - ref).max() <= TOL_MPS
    assert np.abs(np.load(tmp_path / "y1.npy") - ref[:1]).max() <= TOL_MPS


def test_load_exported_both_kinds(exported):
    model, onnx_path, pt_path = exported
    x = _raw_inputs(64, seed=4)
    ref = _eager(model, x)
    for path, kind in ((onnx_path, "onnx"), (pt_path, "torchscript")):
        em = load_exported(path)
        assert em.kind == kind and em.input_columns == list(INPUT_COLUMNS)
        assert np.abs(em.predict(x) - ref).max() <= TOL_MPS
        with pytest.raises(ValueError):
            em.predict(x[:, :7])


def test_export_leaves_model_untouched(exported):
    model, _, _ = exported
    assert model.matmul_layout is False  # the export works on a copy
    assert all(p.requires_grad for p in model.parameters())


def test_unknown_model_type(tmp_path):
    with pytest.raises(ValueError):
        load_exported(tmp_path / "model.h5")
