"""pedspine.sweep: specs and knobs refused before anything runs, seeds that reproduce, the same
table from every executor, resume after a kill, failing cases recorded."""

from __future__ import annotations

import hashlib
import importlib.util
import json
import os
import signal
import subprocess
import sys
import time

import numpy as np
import pandas as pd
import pytest
import sweep_runners
from conftest import REPO
from scipy import stats

from pedspine import anatomy, cli
from pedspine.exceptions import MissingDependencyError, OutputPathError, SweepSpecError
from pedspine.models.recipe import check_offsets
from pedspine.sweep import cache, knobs, parse_spec, read_results, run_sweep, stored_spec
from pedspine.sweep.spec import Case

HAVE_DASK = importlib.util.find_spec("distributed") is not None
DASK_REASON = "dask.distributed is not installed: pip install '.[test]' (or '.[sweep]')"
TESTS = REPO / "tests"

BASE = {"sexes": ["male", "female"], "ages_years": [6, 10.5], "tasks": ["ldc_backpack_8kg"]}


def spec_with(**extra) -> dict:
    return {**BASE, **extra}


def stable(table: pd.DataFrame) -> pd.DataFrame:
    """The table without its one run-dependent column."""
    return table.drop(columns=["solve_time_s"])


# --- spec and knobs ------------------------------------------------------------------------


def test_grid_expands_to_the_cartesian_product_with_stable_ids():
    spec = parse_spec(spec_with(parameters={"load_scale": [0.5, 1.0, 2.0], "csa_scale.ES": 1.2}))
    cases = spec.cases()
    assert len(cases) == spec.n_cases == 2 * 2 * 3
    assert len({c.case_id for c in cases}) == 12
    first = cases[0]
    assert (first.sex, first.age_years, first.task) == ("male", 6.0, "ldc_backpack_8kg")
    assert dict(first.parameters) == {"csa_scale.ES": 1.2, "load_scale": 0.5}
    # an id depends on the inputs only: the same case in another spec, ints or floats
    again = Case(
        "male", 6, None, None, "ldc_backpack_8kg", (("csa_scale.ES", 1.2), ("load_scale", 0.5))
    )
    assert again.case_id == first.case_id
    # ids are on disk, so their recipe is fixed: SHA-256 of the inputs' sorted compact JSON
    text = (
        '{"age_years":6.0,"csa_scale.ES":1.2,"height_m":null,"load_scale":0.5,'
        '"mass_kg":null,"sex":"male","task":"ldc_backpack_8kg"}'
    )
    assert first.case_id == hashlib.sha256(text.encode()).hexdigest()[:16]


@pytest.mark.parametrize(
    ("spec", "key", "suggestion"),
    [
        (spec_with(parameters={"mms_N_per_cm": [90]}), "parameters.mms_N_per_cm", "mms_N_per_cm2"),
        (spec_with(parameters={"csa_scale.EZ": [1.1]}), "parameters.csa_scale.EZ", "csa_scale.ES"),
        ({"sexes": ["male"], "ages": [6], "tasks": ["ldc_backpack_8kg"]}, "ages", "ages_years"),
        (spec_with(sexes=["mael"]), "sexes", "male"),
        (
            spec_with(parameters={"load_scale": {"distribution": "normal", "mean": 1, "sdd": 0.1}}),
            "parameters.load_scale.sdd",
            "sd",
        ),
        (
            spec_with(
                parameters={"load_scale": {"distribution": "uniform", "low": 0, "high": 2}},
                sampling={"method": "monte_carl", "samples": 3, "seed": 1},
            ),
            "sampling.method",
            "monte_carlo",
        ),
    ],
)
def test_unknown_names_are_refused_with_the_key_and_close_names(spec, key, suggestion):
    with pytest.raises(SweepSpecError, match="did you mean") as info:
        parse_spec(spec)
    assert info.value.key == key
    assert suggestion in info.value.suggestions


@pytest.mark.parametrize(
    ("spec", "key"),
    [
        ({"sexes": ["male"], "tasks": ["ldc_backpack_8kg"]}, "ages_years"),
        (spec_with(ages_years=[6, -1]), "ages_years[1]"),
        (spec_with(ages_years=[6, 6]), "ages_years"),
        (spec_with(ages_years=[]), "ages_years"),
        (spec_with(parameters={"load_scale": [1, "a"]}), "parameters.load_scale[1]"),
        (spec_with(parameters={"load_scale": [11.0]}), "parameters.load_scale"),  # out of range
        (
            spec_with(parameters={"load_scale": {"distribution": "normal", "mean": 1, "sd": 0.5}}),
            "sampling",
        ),  # a distribution needs a seeded sampling table
        (spec_with(sampling={"method": "monte_carlo", "samples": 3, "seed": 1}), "sampling"),
        (
            spec_with(
                parameters={"mms_N_per_cm2": {"distribution": "normal", "mean": 100, "sd": 80}},
                sampling={"method": "monte_carlo", "samples": 200, "seed": 1},
            ),
            "parameters.mms_N_per_cm2",
        ),  # draws below the knob's range: truncate with low/high
        (
            spec_with(
                parameters={"load_scale": {"distribution": "uniform", "low": 2, "high": 1}},
                sampling={"method": "monte_carlo", "samples": 3, "seed": 1},
            ),
            "parameters.load_scale.high",
        ),
        (
            spec_with(
                parameters={
                    "load_scale": {"distribution": "lognormal", "median": 1, "sigma_log": 0.1}
                },
                sampling={"method": "monte_carlo", "samples": 0, "seed": 1},
            ),
            "sampling.samples",
        ),
    ],
)
def test_malformed_specs_name_the_key(spec, key):
    with pytest.raises(SweepSpecError) as info:
        parse_spec(spec)
    assert info.value.key == key, str(info.value)
    assert repr(key) in str(info.value)


@pytest.mark.parametrize(
    ("spec", "key", "shown"),
    [
        (spec_with(ages_years=[5, 19]), "ages_years[0]", ("5 years", "6 to 18")),
        (spec_with(ages_years=[6, 19]), "ages_years[1]", ("19 years", "6 to 18")),
        (spec_with(ages_years=[6, 18.5]), "ages_years[1]", ("18.5 years", "6 to 18")),
        (spec_with(height_m=140), "height_m[0]", ("140 m", "did you give centimetres?")),
        (
            spec_with(ages_years=[10], height_m=[1.4], mass_kg=[30, 300]),
            "mass_kg[1]",
            ("300 kg", "a male of 10 years, 1.4 m tall", "21.275 to 69.423 kg"),
        ),
        (
            spec_with(ages_years=[10], height_m=[1.4], mass_kg=[30000]),
            "mass_kg[0]",
            ("did you give grams?",),
        ),
        # 1.7 m is plausible at 10.5 years, not at 6 (the first subject refused is named)
        (spec_with(height_m=[1.3, 1.7]), "height_m[1]", ("1.7 m", "a male of 6 years")),
        # a mass alone is judged with the tables' stature (female 6: 1.174 m)
        (spec_with(sexes=["female"], mass_kg=60), "mass_kg[0]", ("a female of 6 years, 1.174",)),
        (spec_with(allow_unusual_size="yes"), "allow_unusual_size", ("'yes'", "true | false")),
    ],
)
def test_subjects_outside_the_models_are_refused_when_parsed(spec, key, shown):
    """Ages outside 6-18 and implausible sizes (what load_model would refuse in every case)
    are refused in one line naming the key, the value and what is accepted."""
    with pytest.raises(SweepSpecError) as info:
        parse_spec(spec)
    message = str(info.value)
    assert info.value.key == key, message
    assert "\n" not in message and f"sweep spec key {key!r}" in message
    for text in shown:
        assert text in message, message


def test_unusual_sizes_are_allowed_when_the_spec_says_so():
    spec = parse_spec(spec_with(height_m=1.7, mass_kg=[20.0], allow_unusual_size=True))
    assert spec.allow_unusual_size and all(c.allow_unusual_size for c in spec.cases())
    plain = parse_spec(spec_with(height_m=1.3))
    assert not any(c.allow_unusual_size for c in plain.cases())
    # the override is not an input: the same subject has the same id either way
    twin = parse_spec(spec_with(height_m=1.3, allow_unusual_size=True))
    assert [c.case_id for c in twin.cases()] == [c.case_id for c in plain.cases()]


def test_the_task_runner_passes_the_override_to_load_model(monkeypatch):
    import pedspine.models.load as load_module
    from pedspine.sweep import task_runner

    seen = []
    monkeypatch.setattr(load_module, "load_model", lambda *a, **k: seen.append(k))
    for case in parse_spec(spec_with(height_m=1.7, allow_unusual_size=True)).cases()[:1]:
        task_runner._model(case)
    assert seen and seen[0]["allow_unusual_size"] is True and seen[0]["height_m"] == 1.7


def test_an_implausible_subject_is_refused_before_any_case_runs(tmp_path):
    sweep_runners.CALLS.clear()
    out = tmp_path / "never"
    with pytest.raises(SweepSpecError, match="centimetres"):
        run_sweep(
            spec_with(height_m=[1.2, 125.0]),
            out,
            executor="inprocess",
            case_runner=sweep_runners.Arithmetic(),
        )
    assert sweep_runners.CALLS == []
    assert not out.exists()


def test_unknown_knob_is_refused_before_any_case_runs(tmp_path):
    sweep_runners.CALLS.clear()
    out = tmp_path / "never"
    spec = spec_with(parameters={"load_scale": [1.0], "mms_N_per_cm": [90]})
    with pytest.raises(SweepSpecError, match="mms_N_per_cm2"):
        run_sweep(spec, out, executor="inprocess", case_runner=sweep_runners.Arithmetic())
    assert sweep_runners.CALLS == []
    assert not out.exists()


def test_the_task_runner_refuses_an_unknown_task_before_any_case(tmp_path):
    with pytest.raises(SweepSpecError, match="'lifting'"):
        run_sweep(
            spec_with(tasks=["lifting"]), tmp_path / "b", executor="inprocess", progress=False
        )
    assert not (tmp_path / "b").exists()


@pytest.mark.slow
def test_an_alignment_knob_rebuilds_the_model(tmp_path):
    spec = {
        "sexes": ["male"],
        "ages_years": [10],
        "tasks": ["standing_relaxed"],
        "parameters": {"alignment_offset_deg.L4_L5": [0.0, 8.0]},
    }
    table = run_sweep(spec, tmp_path, executor="inprocess", progress=False)
    shear = table[table["output"] == "spinal_load.L4/L5.shear_ap_N"]
    by = shear.set_index("alignment_offset_deg.L4_L5")["value"]
    assert by[0.0] != pytest.approx(by[8.0], abs=1e-3), by  # a more lordotic L4/L5 shears otherwise


def test_knob_registry_matches_the_models():
    registry = knobs.knobs()
    groups = {n.split(".", 1)[1] for n in knobs.knobs_of_kind("model_strength") if "." in n}
    assert groups == set(anatomy.muscle_groups())
    from pedspine import Model

    joints = {j for j in Model.shipped("adult_female").pin_model.names}
    coordinates = set(Model.shipped("adult_female").independent_coordinates)
    for name in knobs.knobs_of_kind("model_geometry"):
        if name.startswith("scoliosis."):  # one curve's knobs: tests/test_scoliosis_sweep.py
            continue
        key = name.split(".", 1)[1]
        level, _, axis = key.partition(".")
        rotation = {"": 1, "LB": 2, "AR": 3}[axis]  # the joint's FE, LB, AR coordinates
        assert f"{level}_IVDjnt_rotation{rotation}" in joints, name
        assert f"{level}_{axis or 'FE'}" in coordinates, name
        # what load_model accepts as an alignment offset, at both ends of the knob's range
        k = registry[name]
        assert check_offsets({key: k.low}) and check_offsets({key.replace("_", "/"): k.high}), name
    # load_scale multiplies held masses, which must stay >= 0 kg (HeldMass)
    assert registry["load_scale"].low >= 0
    assert registry["mms_N_per_cm2"].default == 100.0  # Schmid et al. 2020, §2.2.2
    for k in registry.values():
        assert k.kind in knobs.KINDS and k.low <= k.default <= k.high, k
    from pedspine import data

    assert all(str(r["source"]).strip() for r in data.load_table("sweep_knobs"))


# --- sampling --------------------------------------------------------------------------------


def mms_spec(method: str, seed: int, samples: int = 40) -> dict:
    dist = {"distribution": "normal", "mean": 100, "sd": 20, "low": 50, "high": 150}
    return {
        "sexes": ["female"],
        "ages_years": [8],
        "tasks": ["ldc_backpack_8kg"],
        "parameters": {
            "mms_N_per_cm2": dist,
            "load_scale": {"distribution": "uniform", "low": 0.5, "high": 2.0},
        },
        "sampling": {"method": method, "samples": samples, "seed": seed},
    }


def draws(spec: dict, name: str) -> np.ndarray:
    return np.array([c.parameter(name) for c in parse_spec(spec).cases()])


@pytest.mark.parametrize("method", ["monte_carlo", "latin_hypercube"])
def test_seeds_reproduce_and_differ(method):
    a = draws(mms_spec(method, 7), "mms_N_per_cm2")
    assert np.array_equal(a, draws(mms_spec(method, 7), "mms_N_per_cm2"))
    assert not np.array_equal(a, draws(mms_spec(method, 8), "mms_N_per_cm2"))
    assert np.all((a >= 50) & (a <= 150))  # truncated to [low, high]
    ids = [c.case_id for c in parse_spec(mms_spec(method, 7)).cases()]
    assert ids == [c.case_id for c in parse_spec(mms_spec(method, 7)).cases()]


def test_latin_hypercube_puts_one_sample_in_each_stratum():
    n = 40
    u = stats.uniform(0.5, 1.5).cdf(draws(mms_spec("latin_hypercube", 3, n), "load_scale"))
    assert sorted(np.floor(u * n).astype(int)) == list(range(n))
    # the truncated normal: its own CDF on [50, 150] is uniform per stratum as well
    norm = stats.norm(100, 20)
    x = draws(mms_spec("latin_hypercube", 3, n), "mms_N_per_cm2")
    v = (norm.cdf(x) - norm.cdf(50)) / (norm.cdf(150) - norm.cdf(50))
    assert sorted(np.floor(v * n).astype(int)) == list(range(n))


def test_monte_carlo_draws_follow_the_distribution():
    x = draws(mms_spec("monte_carlo", 11, 2000), "mms_N_per_cm2")
    # truncated at +-2.5 sd: mean 100 by symmetry, sd 20 x 0.9... (scipy truncnorm)
    expected = stats.truncnorm(-2.5, 2.5, loc=100, scale=20)
    assert abs(x.mean() - expected.mean()) < 4 * expected.std() / np.sqrt(len(x))
    assert stats.kstest(x, expected.cdf).pvalue > 0.001


# --- executors: the same table ---------------------------------------------------------------

SMALL = spec_with(
    sexes=["male", "female"],
    ages_years=[7.5],
    parameters={
        "load_scale": [0.5, 1.0],
        "mms_N_per_cm2": {"distribution": "uniform", "low": 80, "high": 120},
    },
    sampling={"method": "latin_hypercube", "samples": 2, "seed": 5},
)


@pytest.fixture(scope="module")
def inprocess_table(tmp_path_factory):
    return run_sweep(SMALL, tmp_path_factory.mktemp("inproc"), executor="inprocess", progress=False)


def test_default_runner_gives_spinal_loads(inprocess_table):
    t = inprocess_table
    assert set(t["status"]) == {"ok"}, t[["status", "note"]].drop_duplicates()
    assert t["case_id"].nunique() == 8
    assert (t.groupby("case_id").size() == t.groupby("case_id").size().iloc[0]).all()
    comp = t[t["output"] == "spinal_load.L5/S1.compression_N"]
    weight = t[t["output"] == "body_weight_N"].set_index("case_id")["value"]
    per_bw = comp.set_index("case_id")["value"] / weight
    assert ((per_bw > 0.5) & (per_bw < 3)).all(), per_bw  # standing: about one body weight
    # the 8 kg backpack x load_scale: more load, more compression, same subject and strength
    by = comp.set_index(["sex", "mms_N_per_cm2", "load_scale"])["value"].unstack()
    assert (by[1.0] > by[0.5]).all()
    assert (comp["unit"] == "N").all()


@pytest.mark.slow  # the pool itself is run in the fast set by test_each_worker_builds_...
def test_process_pool_gives_the_same_table(inprocess_table, tmp_path):
    table = run_sweep(SMALL, tmp_path, executor="process", workers=2, progress=False)
    pd.testing.assert_frame_equal(stable(table), stable(inprocess_table), check_exact=True)


@pytest.mark.slow
@pytest.mark.skipif(not HAVE_DASK, reason=DASK_REASON)
def test_dask_local_cluster_gives_the_same_table(inprocess_table, tmp_path):
    from dask.distributed import Client, LocalCluster

    with (
        LocalCluster(
            n_workers=2, threads_per_worker=1, processes=False, dashboard_address=None
        ) as cluster,
        Client(cluster) as client,
    ):
        table = run_sweep(SMALL, tmp_path, client=client, progress=False)
        assert client.status == "running"  # a client given from Python stays open
    pd.testing.assert_frame_equal(stable(table), stable(inprocess_table), check_exact=True)


@pytest.mark.slow
def test_each_worker_builds_each_model_once(tmp_path):
    spec = spec_with(sexes=["male"], ages_years=[6, 9], parameters={"load_scale": [0.5, 1, 1.5]})
    spec["parameters"]["csa_scale.ES"] = [0.8, 1.0, 1.2, 1.4]  # 2 models x 12 cases each
    table = run_sweep(
        spec,
        tmp_path,
        executor="process",
        workers=2,
        batch_size=2,
        case_runner=sweep_runners.CacheProbe(),
        progress=False,
    )
    wide = table.pivot(index="case_id", columns="output", values="value")
    assert len(wide) == 24
    builds_per_worker = wide.groupby("pid")["builds"].max()
    assert (builds_per_worker <= 2).all(), builds_per_worker  # 2 model keys, 12 batches


def test_missing_dask_names_the_install(monkeypatch, tmp_path):
    monkeypatch.setitem(sys.modules, "dask", None)
    with pytest.raises(MissingDependencyError, match=r"pip install 'pedspine\[sweep\]'"):
        run_sweep(
            spec_with(),
            tmp_path,
            scheduler="tcp://127.0.0.1:1",
            case_runner=sweep_runners.Arithmetic(),
            progress=False,
        )


# --- failures and resume ---------------------------------------------------------------------


def test_a_failing_case_is_recorded_and_the_sweep_goes_on(tmp_path):
    spec = spec_with(parameters={"load_scale": [0.5, 1.0, 2.0]})
    table = run_sweep(
        spec,
        tmp_path,
        executor="inprocess",
        case_runner=sweep_runners.FailsAboveOne(),
        progress=False,
    )
    failed = table[table["status"] == "error"]
    assert len(failed) == 4 and (failed["load_scale"] == 2.0).all()
    assert failed["error"].str.startswith("InvalidValueError: load_scale = 2.0").all()
    assert failed["output"].eq("").all() and failed["value"].isna().all()
    ok = table[table["status"] == "ok"]
    assert len(ok) == 8 * 2 and ok["error"].eq("").all()
    product = ok[ok["output"] == "product"]
    assert np.allclose(product["value"], product["age_years"] * product["load_scale"])
    # failed cases are on disk: the same command does not run them again
    sweep_runners.CALLS.clear()
    again = run_sweep(
        spec,
        tmp_path,
        executor="inprocess",
        case_runner=sweep_runners.FailsAboveOne(),
        progress=False,
    )
    assert sweep_runners.CALLS == []
    pd.testing.assert_frame_equal(again, table)


def test_resume_computes_only_the_missing_cases(tmp_path):
    runner = sweep_runners.Arithmetic()
    spec = spec_with(parameters={"load_scale": [1.0, 2.0]})
    run_sweep(spec, tmp_path / "r", executor="inprocess", case_runner=runner, progress=False,
              chunk_cases=1, batch_size=1)  # fmt: skip
    chunks = sorted((tmp_path / "r" / "chunks").glob("part-*.parquet"))
    lost = set(pd.read_parquet(chunks[-1])["case_id"]) | set(pd.read_parquet(chunks[0])["case_id"])
    for path in (chunks[0], chunks[-1]):  # as if the sweep had stopped before them
        path.unlink()
    sweep_runners.CALLS.clear()
    resumed = run_sweep(
        spec, tmp_path / "r", executor="inprocess", case_runner=runner, progress=False
    )
    assert set(sweep_runners.CALLS) == lost and len(sweep_runners.CALLS) == 2
    fresh = run_sweep(
        spec, tmp_path / "f", executor="inprocess", case_runner=runner, progress=False
    )
    pd.testing.assert_frame_equal(stable(resumed), stable(fresh), check_exact=True)
    assert len(read_results(tmp_path / "r")) == len(fresh)


SPEC_A = spec_with(ages_years=[6], parameters={"load_scale": [1.0, 2.0]})
SPEC_B = spec_with(ages_years=[6, 10.5], parameters={"load_scale": [1.0, 2.0]})


def test_another_specs_folder_is_refused_before_any_case(tmp_path):
    runner = sweep_runners.Arithmetic()
    run_sweep(SPEC_A, tmp_path, executor="inprocess", case_runner=runner, progress=False)
    before = sorted(p.name for p in (tmp_path / "chunks").iterdir())
    manifest = (tmp_path / "sweep.json").read_bytes()
    sweep_runners.CALLS.clear()
    with pytest.raises(OutputPathError, match="another sweep spec") as info:
        run_sweep(SPEC_B, tmp_path, executor="inprocess", case_runner=runner, progress=False)
    assert "a new folder for this spec (--out NEW_FOLDER)" in str(info.value)
    assert parse_spec(SPEC_A).sha256()[:12] in str(info.value)
    assert sweep_runners.CALLS == []
    assert sorted(p.name for p in (tmp_path / "chunks").iterdir()) == before
    assert (tmp_path / "sweep.json").read_bytes() == manifest


def test_cli_refuses_another_specs_folder_in_one_line(tmp_path, capsys):
    spec = tmp_path / "spec.toml"
    spec.write_text(KILL_SPEC)
    out = tmp_path / "out"
    args = ["sweep", str(spec), "--out", str(out), "--executor", "inprocess", "--runner",
            "sweep_runners:Arithmetic", "--no-progress"]  # fmt: skip
    assert cli.main(args) == 0
    spec.write_text(KILL_SPEC.replace("load_scale = [0.5, 1.0, 1.5, 2.0]", "load_scale = 3.0"))
    capsys.readouterr()
    assert cli.main(args) == 2
    err = capsys.readouterr().err
    assert err.startswith("pedspine: error: argument --out: ") and err.count("\n") == 1, err
    assert "another sweep spec" in err and "--out NEW_FOLDER" in err, err


def test_the_same_spec_written_otherwise_resumes_and_is_stored(tmp_path):
    """Key order, ints for floats, a scalar for a one-element list and the name do not change
    the spec: the second run computes nothing; sweep.json holds the spec as parsed."""
    runner = sweep_runners.Arithmetic()
    run_sweep(SPEC_B, tmp_path, executor="inprocess", case_runner=runner, progress=False)
    again = {"name": "renamed", "tasks": "ldc_backpack_8kg", "ages_years": [6.0, 10.5],
             "parameters": {"load_scale": [1, 2]}, "sexes": ["male", "female"]}  # fmt: skip
    sweep_runners.CALLS.clear()
    run_sweep(again, tmp_path, executor="inprocess", case_runner=runner, progress=False)
    assert sweep_runners.CALLS == []
    stored = stored_spec(tmp_path)
    assert stored == parse_spec(SPEC_B)
    assert [c.case_id for c in stored.cases()] == [c.case_id for c in parse_spec(SPEC_B).cases()]
    manifest = json.loads((tmp_path / "sweep.json").read_text())
    assert manifest["spec_sha256"] == parse_spec(again).sha256() == stored.sha256()


def test_spec_to_dict_round_trips_with_distributions():
    spec = parse_spec(spec_with(height_m=[1.2, 1.3], parameters={
        "load_scale": [1.0, 2.0],
        "mms_N_per_cm2": {"distribution": "normal", "mean": 100, "sd": 20, "low": 50, "high": 150},
    }, sampling={"method": "latin_hypercube", "samples": 3, "seed": 4}))  # fmt: skip
    again = parse_spec(spec.to_dict())
    assert again == spec and again.draws == spec.draws
    other = parse_spec({**spec.to_dict(), "sampling": {**spec.to_dict()["sampling"], "seed": 5}})
    assert other.sha256() != spec.sha256()


def test_spec_to_dict_round_trips_the_size_override():
    """A stored spec with allow_unusual_size parses again (its sizes would be refused
    without it); a spec without the key keeps the dict (and hash) it had before the key."""
    spec = parse_spec(spec_with(height_m=1.7, allow_unusual_size=True))
    assert parse_spec(spec.to_dict()) == spec and spec.to_dict()["allow_unusual_size"] is True
    assert "allow_unusual_size" not in parse_spec(spec_with(height_m=1.3)).to_dict()


def test_a_format_1_folder_is_taken_over_by_its_spec_and_refused_by_another(tmp_path):
    """Folders written before sweep.json stored the spec hold only the runner."""
    runner = sweep_runners.Arithmetic()
    run_sweep(SPEC_A, tmp_path, executor="inprocess", case_runner=runner, progress=False)
    old = json.dumps({"format": 1, "runner": runner.name})
    (tmp_path / "sweep.json").write_text(old)
    with pytest.raises(OutputPathError, match="4 cases that spec 'sweep' does not have"):
        run_sweep(SPEC_A | {"ages_years": [7]}, tmp_path, executor="inprocess",
                  case_runner=runner, progress=False)  # fmt: skip
    assert (tmp_path / "sweep.json").read_text() == old
    sweep_runners.CALLS.clear()
    run_sweep(SPEC_B, tmp_path, executor="inprocess", case_runner=runner, progress=False)
    assert len(sweep_runners.CALLS) == 4  # SPEC_B holds SPEC_A's cases: only the 10.5-year-olds
    assert stored_spec(tmp_path) == parse_spec(SPEC_B)


def test_another_runners_folder_is_refused(tmp_path):
    run_sweep(
        spec_with(),
        tmp_path,
        executor="inprocess",
        case_runner=sweep_runners.Arithmetic(),
        progress=False,
    )
    with pytest.raises(OutputPathError, match="FailsAboveOne"):
        run_sweep(
            spec_with(),
            tmp_path,
            executor="inprocess",
            case_runner=sweep_runners.FailsAboveOne(),
            progress=False,
        )


def test_half_written_chunks_are_ignored_and_cleaned(tmp_path):
    runner = sweep_runners.Arithmetic()
    table = run_sweep(
        spec_with(), tmp_path, executor="inprocess", case_runner=runner, progress=False
    )
    junk = tmp_path / "chunks" / ".tmp-part-0-0-000001.parquet"
    junk.write_bytes(b"PAR1 half a file")
    again = run_sweep(
        spec_with(), tmp_path, executor="inprocess", case_runner=runner, progress=False
    )
    pd.testing.assert_frame_equal(again, table)
    assert not junk.exists()


KILL_SPEC = """
name = "kill-test"
sexes = ["male", "female"]
ages_years = [6, 7, 8, 9, 10]
tasks = ["ldc_backpack_8kg"]
[parameters]
load_scale = [0.5, 1.0, 1.5, 2.0]
"""


@pytest.mark.parametrize(
    "signum",
    [signal.SIGTERM, pytest.param(signal.SIGKILL, marks=pytest.mark.slow)],
    ids=["SIGTERM", "SIGKILL"],
)
def test_a_killed_cli_sweep_resumes_to_the_same_table(tmp_path, signum):
    spec = tmp_path / "spec.toml"
    spec.write_text(KILL_SPEC)
    out = tmp_path / "out"
    env = {
        **os.environ,
        "PYTHONPATH": os.pathsep.join([str(REPO), str(TESTS)]),
        "SWEEP_TEST_DELAY_S": "0.05",
    }
    command = [
        sys.executable,
        "-m",
        "pedspine",
        "sweep",
        str(spec),
        "--out",
        str(out),
        "--executor",
        "inprocess",
        "--runner",
        "sweep_runners:Arithmetic",
        "--chunk-cases",
        "3",
        "--no-progress",
    ]
    proc = subprocess.Popen(command, env=env, stdout=subprocess.PIPE, stderr=subprocess.PIPE)
    deadline = time.monotonic() + 60
    while not list((out / "chunks").glob("part-*.parquet")):
        assert proc.poll() is None, proc.communicate()
        assert time.monotonic() < deadline, "no chunk written within 60 s"
        time.sleep(0.02)
    proc.send_signal(signum)
    _, err = proc.communicate(timeout=60)
    if signum == signal.SIGTERM:
        assert proc.returncode == 130, err
        assert b"run the same command to resume" in err
    else:
        assert proc.returncode == -signal.SIGKILL
    runner = sweep_runners.Arithmetic()
    n_total = parse_spec(spec).n_cases
    n_done = read_results(out)["case_id"].nunique()
    assert 0 < n_done < n_total, "the sweep was not stopped mid-way"
    sweep_runners.CALLS.clear()
    resumed = run_sweep(spec, out, executor="inprocess", case_runner=runner, progress=False)
    assert len(sweep_runners.CALLS) == n_total - n_done
    fresh = run_sweep(
        spec, tmp_path / "fresh", executor="inprocess", case_runner=runner, progress=False
    )
    pd.testing.assert_frame_equal(stable(resumed), stable(fresh), check_exact=True)


def test_cli_refuses_an_unknown_knob(tmp_path, capsys):
    spec = tmp_path / "bad.toml"
    spec.write_text(KILL_SPEC.replace("load_scale", "load_scael"))
    assert cli.main(["sweep", str(spec), "--out", str(tmp_path / "o"), "--no-progress"]) == 2
    err = capsys.readouterr().err
    assert "sweep spec key 'parameters.load_scael'" in err and "'load_scale'" in err
    assert not (tmp_path / "o").exists()


def test_cli_refuses_ages_outside_the_models_in_one_line(tmp_path, capsys):
    spec = tmp_path / "ages.toml"
    spec.write_text(KILL_SPEC.replace("[6, 7, 8, 9, 10]", "[5, 19]"))
    assert cli.main(["sweep", str(spec), "--out", str(tmp_path / "o"), "--no-progress"]) == 2
    err = capsys.readouterr().err.strip()
    assert "\n" not in err and "'ages_years[0]'" in err and "5 years" in err, err
    assert "6 to 18" in err and not (tmp_path / "o").exists()


def test_cli_runs_the_default_runner(tmp_path, capsys):
    spec = tmp_path / "s.toml"
    spec.write_text('sexes = ["female"]\nages_years = [12.25]\ntasks = ["ldc_backpack_8kg"]\n')
    code = cli.main(
        [
            "sweep",
            str(spec),
            "--out",
            str(tmp_path / "o"),
            "--executor",
            "inprocess",
            "--no-progress",
        ]
    )
    assert code == 0
    assert "1 cases (1 ok)" in capsys.readouterr().out
    table = read_results(tmp_path / "o")
    assert set(table["output"]) >= {
        "spinal_load.L4/L5.compression_N",
        "spinal_load.L5/S1.compression_N",
    }
    cache.clear()


# --- strength knobs --------------------------------------------------------------------------


def test_strength_multipliers_per_fascicle():
    from pedspine.sweep.strength import strength_multipliers

    groups = np.array(["ES", "MF", "lower_limb", "neck", ""], dtype=object)
    scale = strength_multipliers({"mms_N_per_cm2": 80.0, "csa_scale.ES": 1.5}, groups)
    # mms 80 of the default 100 on trunk fascicles; ES also x 1.5; limbs, neck, unknown: 1
    assert np.allclose(scale, [1.2, 0.8, 1.0, 1.0, 1.0])


def test_the_task_runner_applies_strength_knobs(tmp_path):
    spec = {
        "sexes": ["male"],
        "ages_years": [10],
        "tasks": ["ldc_backpack_8kg"],
        "parameters": {"mms_N_per_cm2": [60.0, 140.0], "load_scale": 2.0},
    }
    table = run_sweep(spec, tmp_path, executor="inprocess", progress=False)
    act = table[table["output"] == "max_activation"].set_index("mms_N_per_cm2")["value"]
    assert act[60.0] > act[140.0]  # weaker trunk muscles work closer to their maximum
    weight = table[table["output"] == "body_weight_N"]["value"]
    assert weight.nunique() == 1  # strength changes no mass


@pytest.mark.parametrize(
    ("options", "match"),
    [
        ({"executor": "dask"}, "scheduler address"),
        ({"executor": "threads"}, "inprocess"),
        ({"executor": "process", "workers": 0}, "integer >= 1"),
    ],
)
def test_a_bad_executor_is_refused_before_the_folder_is_made(tmp_path, options, match):
    from pedspine.exceptions import InvalidValueError

    with pytest.raises(InvalidValueError, match=match):
        run_sweep(
            spec_with(),
            tmp_path / "o",
            case_runner=sweep_runners.Arithmetic(),
            progress=False,
            **options,
        )
    assert not (tmp_path / "o").exists()


def test_batches_keep_a_model_on_one_worker_yet_spread_one_model_over_all():
    from pedspine.sweep.run import MAX_BATCH, batches_of

    many = [
        Case(sex, age, None, None, "standing_relaxed", (("load_scale", 1.0 + k / 100),))
        for sex in ("male", "female")
        for age in range(6, 19)
        for k in range(40)
    ]
    batches = batches_of(many, n_workers=2)
    assert sorted(len(b) for b in batches) == [40] * 26  # one batch per model
    assert all(len({c.model_key for c in b}) == 1 for b in batches)
    one = [
        Case("male", 10, None, None, "standing_relaxed", (("load_scale", k),)) for k in range(1000)
    ]
    batches = batches_of([*one], n_workers=2)
    assert len(batches) >= 2 * 2 and all(len(b) >= MAX_BATCH for b in batches)
    assert sum(len(b) for b in batches) == 1000


def test_reading_results_leaves_a_running_writers_temporary_chunk_alone(tmp_path):
    """read_results is read-only; a writer's .tmp chunk (its pid in the name, alive) survives
    it, and only a dead writer's is cleaned when a sweep opens the folder."""
    import os

    spec = {"sexes": ["male"], "ages_years": [10], "tasks": ["standing_relaxed"]}
    run_sweep(spec, tmp_path, executor="inprocess", progress=False)
    chunks = tmp_path / "chunks"
    alive = chunks / f".tmp-part-{0:020d}-{os.getpid()}-000001.parquet"
    dead = chunks / f".tmp-part-{0:020d}-999999999-000001.parquet"
    alive.write_bytes(b"being written")
    dead.write_bytes(b"left by a killed process")
    read_results(tmp_path)
    assert alive.exists() and dead.exists()
    run_sweep(spec, tmp_path, executor="inprocess", progress=False)  # opens the folder: resume
    assert alive.exists() and not dead.exists()


@pytest.mark.slow
def test_batches_running_at_an_interruption_are_handed_back_not_dropped(monkeypatch):
    """Ctrl-C / SIGTERM while workers run: the batches not started are cancelled, the running
    ones finish and come back in ``salvaged`` (run_sweep writes them) instead of being lost."""
    from pedspine.sweep.executors import ProcessExecutor

    monkeypatch.setenv("SWEEP_TEST_DELAY_S", "0.3")  # inherited by the spawned workers
    cases = [Case("male", 6 + k, None, None, "t", (("load_scale", 1.0),)) for k in range(8)]
    ex = ProcessExecutor(2)
    with ex:
        gen = ex.map_unordered([[c] for c in cases], sweep_runners.Arithmetic())
        first = next(gen)
        with pytest.raises(KeyboardInterrupt):
            gen.throw(KeyboardInterrupt)
    handed = {r.case.case_id for r in first}
    salvaged = {r.case.case_id for batch in ex.salvaged for r in batch}
    assert salvaged and not salvaged & handed, (handed, salvaged)
    assert len(handed | salvaged) < len(cases)  # the batches not started were cancelled
    assert all(r.status == "ok" for batch in ex.salvaged for r in batch)


@pytest.mark.slow
def test_a_lateral_bending_knob_rebuilds_the_model(tmp_path):
    spec = {
        "sexes": ["female"],
        "ages_years": [12],
        "tasks": ["standing_relaxed"],
        "parameters": {"alignment_offset_deg.T8_T9.LB": [0.0, 6.0]},
    }
    table = run_sweep(spec, tmp_path, executor="inprocess", progress=False)
    shear = table[table["output"] == "spinal_load.T12/L1.shear_ml_N"]
    by = shear.set_index("alignment_offset_deg.T8_T9.LB")["value"]
    # straight: no lateral shear but the base model's asymmetry (< 1 N); with T8/T9 bent the
    # trunk above leans sideways and the thoracolumbar junction carries a lateral shear
    assert abs(by[0.0]) < 1.0 and abs(by[6.0]) > 2.0, by
