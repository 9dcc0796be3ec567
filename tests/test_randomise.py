"""Airframe randomisation in the factory (issue 13): ``build_dataset --randomise FILE``.

- the ``param:<path>`` columns are there, within their distributions' support, and
  reproducible (sample i's values depend on (seed, i) only: another chunking gives the same);
- every converged trim of a small randomised build, replayed in plain JSBSim (README's recipe:
  a new FGFDMExec, property names and JSBSim's units only, nothing of the solvers) with that
  row's parameters set, has accelerations below JSBSim's trim tolerance (1e-3 ft/s^2,
  1e-4 rad/s^2), for JSBSim at both levels and for the in-house backend (whose rows JSBSim's
  paper level must fly: an independent check of the in-house parameter path); the same rows
  replayed on the nominal airframe fail it (the check can fail);
- a file whose every distribution sits on the nominal value gives rows equal to a build
  without ``--randomise`` (all but the solve time);
- bad input: one line, exit 2, nothing written.
"""

import math
from pathlib import Path

import jsbsim
import numpy as np
import polars as pl
import pytest
from trim_helpers import frozen_accelerations, write_row_ic_and_wind

from wind_factory import dataset as ds
from wind_factory.factory import BuildConfig, build_dataset, cli
from wind_factory.factory.aircraft import REPO_ROOT
from wind_factory.jsbsim.properties import P
from wind_factory.model.airframe import load_airframe
from wind_factory.randomise import RandomiseError, load_randomise, nominal_parameters
from wind_factory.runner import InProcessRunner
from wind_factory.trim.jsbsim_trim import JSBSIM_ACC_TOL

EXAMPLE = REPO_ROOT / "aircraft" / "maraal" / "randomise.toml"
PARAM = ds.PARAM_PREFIX


def _build(tmp_path, name, runner=None, **kw):
    """One worker: a pool process, or with `runner` InProcessRunner() this process (no worker
    start-up, ~1 s of CPU; the same rows, tests/test_factory_build.py). The reproducibility
    test keeps the pool: a randomised build through a worker process is built there."""
    cfg = BuildConfig(workers=1, chunk_size=kw.pop("chunk_size", 10), **kw)
    out = tmp_path / f"{name}.parquet"
    build_dataset(cfg, out, progress=False, runner=runner)
    return pl.read_parquet(out), ds.read_metadata(out)


@pytest.fixture(scope="module")
def spec():
    return load_randomise(EXAMPLE, load_airframe("maraal"), inhouse=True)


@pytest.mark.slow
def test_columns_within_distributions_and_reproducible(tmp_path, spec):
    a, meta = _build(tmp_path, "a", samples=30, backend="inhouse", randomise=str(EXAMPLE))
    b, _ = _build(tmp_path, "b", samples=30, backend="inhouse", randomise=str(EXAMPLE), chunk_size=30)
    cols = [c for c in a.columns if c.startswith(PARAM)]
    assert cols == list(spec.columns)
    for p in spec.parameters:
        lo, hi = p.distribution.support(p.nominal)
        x = a[PARAM + p.path].to_numpy()
        assert np.all((x >= lo) & (x <= hi)), p.path
        assert np.unique(x).size == 30, p.path     # drawn per sample
    assert a.drop("solve_time_s").equals(b.drop("solve_time_s"))
    # the file is in the metadata: contents and hash
    assert meta["randomise"]["contents"] == EXAMPLE.read_text()
    assert len(meta["randomise"]["sha256"]) == 64


def test_draws_follow_the_distributions(spec):
    """Over 4,000 samples each parameter's mean and sd are those of its distribution
    (4 standard errors)."""
    draws = np.array([[v for _, v in spec.draw(7, i)] for i in range(4000)])
    for k, p in enumerate(spec.parameters):
        m, s = p.distribution.mean_sd_of_d
        if p.distribution.mode == "scale":
            m, s = m * p.nominal, s * abs(p.nominal)
        elif p.distribution.mode == "offset":
            m = m + p.nominal
        x = draws[:, k]
        assert abs(x.mean() - m) <= 4 * s / math.sqrt(len(x)) + 1e-15, p.path
        assert abs(x.std() - s) <= 0.05 * s + 1e-15, p.path


def _plain_replay(row, model, pcols, with_params):
    """README's replay recipe in plain JSBSim (a new FGFDMExec per row, property names and
    JSBSim's units only), with the row's parameters written first: the six accelerations."""
    fdm = jsbsim.FGFDMExec(str(REPO_ROOT))
    fdm.set_debug_level(0)
    assert fdm.load_model(model)
    fdm.set_dt(1.0 / 120.0)
    if with_params:
        for c in pcols:
            prop = P.parameter(c[len(PARAM):])
            fdm[prop.name] = row[c] / prop.to_si
    write_row_ic_and_wind(fdm, row)  # README's replay, steps 1-2
    for prop, col in ((P.elevator_cmd, "elevator_cmd"), (P.aileron_cmd, "aileron_cmd"),
                      (P.rudder_cmd, "rudder_cmd"), (P.throttle_cmd, "throttle")):
        fdm[prop.name] = row[col]
    return frozen_accelerations(fdm, 60)


def _replay(rows, model, *, with_params=True):
    """Max |acceleration| / tolerance of each converged row, replayed in plain JSBSim."""
    pcols = [c for c in rows.columns if c.startswith(PARAM)]
    return np.array([np.max(np.abs(_plain_replay(r, model, pcols, with_params)) / JSBSIM_ACC_TOL)
                     for r in rows.filter(pl.col("converged")).iter_rows(named=True)])


@pytest.mark.parametrize("backend,fidelity,model", [("inhouse", "paper", "maraal_paper"),
                                                    ("jsbsim", "paper", "maraal_paper"),
                                                    ("jsbsim", "full", "maraal")])
def test_every_converged_trim_is_a_trim_of_its_airframe(tmp_path, backend, fidelity, model):
    rows, _ = _build(tmp_path, backend + fidelity, samples=12, backend=backend, fidelity=fidelity,
                     randomise=str(EXAMPLE), runner=InProcessRunner())
    assert rows["converged"].sum() >= 9
    ratio = _replay(rows, model)
    assert np.all(ratio < 1.0), ratio
    # the same rows on the nominal airframe are not trims: the check can fail
    assert np.median(_replay(rows, model, with_params=False)) > 10.0


def _nominal_file(tmp_path, fidelity):
    af = load_airframe("maraal", fidelity=fidelity)
    nom = nominal_parameters(af)
    spec = load_randomise(EXAMPLE, af)
    lines = []
    for p in spec.parameters:
        pair = "[1.0, 1.0]" if p.distribution.mode == "scale" else (
            "[0.0, 0.0]" if p.distribution.mode == "offset" else f"[{nom[p.path]!r}, {nom[p.path]!r}]")
        lines += [f'[randomise."{p.path}"]', 'dist = "uniform"',
                  f"{'value' if p.distribution.mode == 'value' else p.distribution.mode} = {pair}", ""]
    f = tmp_path / "nominal.toml"
    f.write_text("\n".join(lines))
    return f


@pytest.mark.slow
@pytest.mark.parametrize("backend", ["inhouse", "jsbsim"])
def test_nominal_rows_equal_a_build_without_randomise(tmp_path, backend):
    fid = "paper" if backend == "inhouse" else "full"
    f = _nominal_file(tmp_path, fid)
    a, _ = _build(tmp_path, "plain", samples=10, backend=backend, fidelity=fid, runner=InProcessRunner())
    b, _ = _build(tmp_path, "nominal", samples=10, backend=backend, fidelity=fid, randomise=str(f),
                  runner=InProcessRunner())
    keep = [c for c in a.columns if c != "solve_time_s"]
    assert b.select(keep).equals(a.select(keep))


BAD = {
    "unknown property": ('[randomise."maraal/aero/CDX"]\ndist = "uniform"\nscale = [0.9, 1.1]\n',
                         "unknown property"),
    "bad distribution": ('[randomise."maraal/aero/CD0"]\ndist = "beta"\nscale = [0.9, 1.1]\n',
                         "dist must be one of"),
    "reversed pair": ('[randomise."maraal/aero/CD0"]\ndist = "uniform"\nscale = [1.1, 0.9]\n', "lo <= hi"),
    "two modes": ('[randomise."maraal/aero/CD0"]\ndist = "uniform"\nscale = [0.9, 1.1]\noffset = [0, 0]\n',
                  "exactly one of"),
    "unphysical": ('[randomise."maraal/aero/CD0"]\ndist = "normal"\noffset = [0.0, 0.02]\n',
                   "physical range"),
    "unphysical fraction": ('[randomise."maraal/thrust/propeller-fraction"]\ndist = "uniform"\n'
                            'value = [0.0, 1.2]\n', "physical range"),
    "not toml": ("[randomise\n", "invalid TOML"),
}


@pytest.mark.parametrize("case", sorted(BAD))
def test_bad_input_is_one_line_exit_2_nothing_written(tmp_path, capsys, case):
    text, msg = BAD[case]
    f = tmp_path / "r.toml"
    f.write_text(text)
    out = tmp_path / "out" / "d.parquet"
    rc = cli.main(["--backend", "inhouse", "--samples", "5", "--randomise", str(f), "--out", str(out),
                   "--no-progress"])
    err = capsys.readouterr().err
    assert rc == 2
    assert len(err.strip().splitlines()) == 1 and msg in err, err
    assert err.startswith("wf-build-dataset: error: --randomise:"), err
    assert not (tmp_path / "out").exists()


def test_inhouse_refuses_a_full_level_only_parameter():
    f = Path(REPO_ROOT / "aircraft" / "maraal" / "randomise.toml")
    af = load_airframe("maraal")
    text = '[randomise."maraal/aero/stall-M"]\ndist = "uniform"\nscale = [0.9, 1.1]\n'
    from wind_factory.randomise import parse_randomise
    parse_randomise(text, af)            # JSBSim flies it (full level)
    with pytest.raises(RandomiseError, match="in-house model has no such parameter"):
        parse_randomise(text, af, inhouse=True)
    assert f.exists()


def test_sensor_biases_are_drawn_by_the_same_distribution_code():
    """Item 3: a noise profile's per-flight offset is `Distribution('normal', 'offset', (0,
    sigma))` drawn from one uniform per flight, the airframe parameters' code: apply_noise's
    bias equals that draw, and it is truncated at 3 sd."""
    from wind_factory.randomise import Distribution
    from wind_factory.sensors import draws
    from wind_factory.sensors.noise import BIAS_STREAM, apply_noise
    from wind_factory.sensors.profile import profile_from_dict

    prof = profile_from_dict({"name": "t", "elevator_rad": {"offset": {"sigma": 0.01, "source": "test"}}})
    n = 100_000
    frame = pl.DataFrame({"sample_id": np.arange(n), "elevator_rad": np.zeros(n)})
    got = apply_noise(frame, prof, seed=5)["elevator_rad"].to_numpy()
    u = draws.uniform(5, BIAS_STREAM, draws.label_key("elevator_rad"), 2, np.arange(n))
    want = Distribution("normal", "offset", (0.0, 0.01)).draw(np.zeros(n), u)
    assert np.array_equal(got, want)
    assert prof.terms[0].bias == Distribution("normal", "offset", (0.0, 0.01))
    assert np.max(np.abs(got)) <= 0.03 and np.max(np.abs(got)) > 0.029
