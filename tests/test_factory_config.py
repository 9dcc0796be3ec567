"""BuildConfig / BuildPlan: validation without I/O, what the manifest hash covers, how the
sampling is settled, the one aircraft load check, the command line's mapping of fields to
options. The fake solver (tests/test_factory_fakes.py) stands in for the trims."""

from dataclasses import replace

import pytest
import test_factory_fakes as fakes

from wind_factory import dataset as ds
from wind_factory.factory import BuildConfig, FactoryError, SamplingConfig, build_dataset, cli
from wind_factory.factory import config as config_mod
from wind_factory.trim import default_fidelity, make_solver

FAKE = BuildConfig(samples=12, chunk_size=5, backend="fake",
                   solver_factory="test_factory_fakes:make_fake_solver")
#: a stand-in for an airframe's trim-sweep envelope (SamplingConfig keys + notes)
ENVELOPE = {"airspeed_range_mps": [30.0, 40.0], "altitude_range_m": [200.0, 900.0],
            "gamma_range_deg": [-2.0, 2.0], "wind_h_max_mps": 4.0, "wind_v_max_mps": 0.5,
            "notes": {"level_band_mps": [25.0, 50.0]}}


@pytest.mark.parametrize("kw, field", [
    (dict(samples=0), "samples"), (dict(samples=2.5), "samples"), (dict(workers=0), "workers"),
    (dict(chunk_size=-1), "chunk_size"), (dict(batch_size=True), "batch_size"),
    (dict(seed=-1), "seed"), (dict(seed=2**63), "seed"), (dict(time_limit_s=0.0), "time_limit_s"),
    (dict(time_limit_s=float("nan")), "time_limit_s"), (dict(solver_scope="process"), "solver_scope"),
    (dict(mp_context="threads"), "mp_context"), (dict(fidelity="high"), "fidelity"),
    (dict(backend="nope", solver_factory=None), "backend"),
    (dict(solver_factory="no-colon"), "solver_factory"),
    (dict(sampling=[1, 2]), "sampling"),
])
def test_bad_values_are_refused_on_construction_naming_the_field(kw, field, monkeypatch):
    monkeypatch.setattr(config_mod, "resolve_aircraft", lambda *a: pytest.fail("I/O on construction"))
    with pytest.raises(FactoryError) as e:
        replace(FAKE, **kw)
    assert e.value.field == field and str(e.value).startswith(f"{field}: ") and "\n" not in str(e.value)


def test_bad_sampling_setting_is_refused_with_the_samplings_own_message():
    with pytest.raises(FactoryError, match="wind_h_max_mps: inverted range") as e:
        replace(FAKE, sampling={"wind_h_max_mps": -1})
    assert e.value.field is None
    with pytest.raises(FactoryError, match="unknown key"):
        replace(FAKE, sampling={"wind_speed": 3})


def test_hash_covers_what_shapes_the_data_and_not_how_it_is_run():
    base = FAKE.resolve()
    assert replace(FAKE, workers=7, mp_context="fork").resolve().config_hash == base.config_hash
    for change in (dict(seed=1), dict(samples=13), dict(chunk_size=6), dict(batch_size=3),
                   dict(method="other"), dict(solver_scope="chunk"), dict(fidelity="paper"),
                   dict(sampling={"wind_h_max_mps": 9.0}), dict(time_limit_s=1.0)):
        assert replace(FAKE, **change).resolve().config_hash != base.config_hash, change
    m = base.manifest()
    assert m["schema_version"] == ds.SCHEMA_VERSION and m["sampling"] == SamplingConfig().to_dict()
    assert m["solver_factory"] == "test_factory_fakes:make_fake_solver"
    assert "workers" not in m and "mp_context" not in m


def test_each_backend_flies_its_own_fidelity_by_default():
    assert default_fidelity("inhouse") == "paper" and default_fidelity("jsbsim") == "full"
    assert BuildConfig(backend="inhouse", samples=5).resolve().fidelity == "paper"
    assert make_solver(backend="inhouse").fidelity == "paper"
    assert FAKE.resolve().fidelity == "full"  # a backend the package does not know


def test_settings_override_the_airframe_envelope(monkeypatch):
    calls = []
    monkeypatch.setattr(config_mod, "default_envelope",
                        lambda ac, fidelity: calls.append((ac.name, fidelity)) or dict(ENVELOPE))
    cfg = replace(FAKE, backend="jsbsim", aircraft="c172x",
                  sampling={"wind_h_max_mps": 2.5, "heading_deg": 90.0})  # a schema-1 key
    plan = cfg.resolve()
    assert calls == [("c172x", "full")]
    assert plan.sampling.airspeed_range_mps == (30.0, 40.0) and plan.sampling.wind_h_max_mps == 2.5
    assert plan.sampling.track_deg == 90.0
    src = plan.sampling_source
    assert src["base"] == "airframe envelope from trim sweeps"
    assert src["overridden"] == ["track_deg", "wind_h_max_mps"]
    assert src["envelope_notes"] == {"level_band_mps": [25.0, 50.0]}
    # a whole SamplingConfig is used as it is
    given = SamplingConfig(wind_h_max_mps=1.0)
    plan = replace(cfg, sampling=given).resolve()
    assert plan.sampling == given and plan.sampling_source == {"base": "given", "overridden": []}
    # the in-house backend and Maraal fly the paper's envelope
    assert replace(cfg, backend="fake").resolve().sampling_source["base"] == "built-in defaults (the paper's)"


def test_the_cli_checks_the_aircraft_once_and_builds_what_the_config_says(tmp_path, monkeypatch, capsys):
    """Before: the command line and the builder each loaded the airframe in a JSBSim
    subprocess (and each settled the envelope)."""
    checks, envs = [], []
    real = config_mod.check_jsbsim_loads
    monkeypatch.setattr(config_mod, "check_jsbsim_loads", lambda ac: checks.append(ac.name) or real(ac))
    monkeypatch.setattr(config_mod, "default_envelope",
                        lambda ac, fidelity: envs.append(ac.name) or dict(ENVELOPE))
    out = tmp_path / "c.parquet"
    rc = cli.main(["--aircraft", "c172x", "--samples", "12", "--chunk-size", "5", "--no-progress",
                   "--solver-factory", "test_factory_fakes:make_fake_solver", "--wind-h-max", "3",
                   "--workers", "1", "--out", str(out)])
    assert rc == 0, capsys.readouterr().err
    assert checks == ["c172x"] and envs == ["c172x"]
    df, meta = ds.read_dataset(out), ds.read_metadata(out)
    assert df["airspeed_mps"].min() >= 30.0 and df["airspeed_mps"].max() <= 40.0
    assert meta["sampling"]["wind_h_max_mps"] == 3.0
    assert meta["sampling_source"]["overridden"] == ["wind_h_max_mps"]


@pytest.mark.slow
def test_config_and_its_plan_give_the_same_dataset(tmp_path):
    a = build_dataset(FAKE, tmp_path / "a.parquet", progress=False)
    b = build_dataset(FAKE.resolve(), tmp_path / "b.parquet", progress=False)
    assert ds.comparable(ds.read_dataset(a.out)).equals(ds.comparable(ds.read_dataset(b.out)))
    assert a.metadata["config_hash"] == b.metadata["config_hash"]


def test_solver_factory_by_name_and_bad_names(tmp_path):
    assert (replace(FAKE, solver_factory=fakes.make_fake_solver).resolve().config_hash
            == FAKE.resolve().config_hash)
    with pytest.raises(FactoryError, match="cannot import") as e:
        replace(FAKE, solver_factory="test_factory_fakes:no_such").resolve()
    assert e.value.field == "solver_factory"
    with pytest.raises(FactoryError, match="cannot build the fake solver: fake: aircraft file x.xml"):
        replace(FAKE, solver_factory=fakes.make_unloadable).resolve()


@pytest.mark.parametrize("args, line", [
    (["--time-limit", "-1"],
     "wf-build-dataset: error: --time-limit: must be a positive number of seconds, got -1.0"),
    (["--chunk-size", "0"], "wf-build-dataset: error: --chunk-size: must be a positive integer, got 0"),
    (["--seed", "-2"], "wf-build-dataset: error: --seed: must be an integer in [0, 2^63), got -2"),
    (["--wind-bin", "0"], "wf-build-dataset: error: argument --wind-bin: must be > 0, got 0"),
])
def test_cli_names_the_option_of_a_bad_field(tmp_path, monkeypatch, capsys, args, line):
    monkeypatch.chdir(tmp_path)
    assert cli.main(["--samples", "5", "--solver-factory", "test_factory_fakes:make_fake_solver", *args]) == 2
    assert capsys.readouterr().err == line + "\n"
    assert list(tmp_path.iterdir()) == []
