"""The compiled wrapping (pedspine.compiled, pedspine.muscles.wrapping.batched) against the
muscle-by-muscle reference path, which the OpenSim comparisons prove (tests/test_wrapping_vs_
opensim.py, tests/test_base_wrapping_vs_opensim.py): the same numbers, bit for bit, at seeded
poses of the cyclist, a base and a pediatric model; the kernels compiled round as the same code
run by Python; numpy's summation order; stale cached kernels removed."""

from __future__ import annotations

import json
import os
import subprocess
import sys

import numpy as np
import pytest

import pedspine
from pedspine.compiled import clear_stale_kernels
from pedspine.frame import Frame
from pedspine.model import Model
from pedspine.muscles.geometry import MuscleGeometry
from pedspine.muscles.wrapping.cylinder import cylinder_kernel
from pedspine.muscles.wrapping.ellipsoid import ellipsoid_kernel

N_POSES = 12
POSE_SEED = 23
#: wrapping muscle-poses that must wrap for a model's comparison to mean something
MIN_WRAPPED = 50


def _models():
    return {
        "cyclistFullBodyMuscle": Model.shipped("cyclistFullBodyMuscle"),
        "adult_female": Model.shipped("adult_female"),
        "male_12": pedspine.load_model("male", 12),
    }


def _poses(model: Model) -> list[np.ndarray]:
    rng = np.random.default_rng(POSE_SEED)
    return [
        model.configuration(
            {
                c: float(rng.uniform(*model.coordinates[c].range_si))
                for c in model.independent_coordinates
            }
        )
        for _ in range(N_POSES)
    ]


@pytest.mark.parametrize("name", ["cyclistFullBodyMuscle", "adult_female", "male_12"])
def test_compiled_paths_equal_the_reference(name):
    model = _models()[name]
    compiled, reference = MuscleGeometry(model), MuscleGeometry(model, compiled=False)
    assert compiled._compiled is not None and not compiled._by_muscle, name
    wrapped = 0
    for k, q in enumerate(_poses(model)):
        a, b = compiled.at(Frame(model, q)), reference.at(Frame(model, q))
        where = f"{name}, pose {k} (seed {POSE_SEED})"
        _assert_same_state(a, b, where)
        for i, path in a.wrapped_paths.items():  # built by the reference when read
            assert path.length_m == a.lengths_m[i], f"{where}, muscle {i}"
        wrapped += sum(any(w is not None for w in p.wraps) for p in a.wrapped_paths.values())
    assert wrapped >= MIN_WRAPPED, f"{name}: only {wrapped} wrapping muscle-poses wrap"


def _bits(a: np.ndarray) -> np.ndarray:
    """The array's bit patterns (signed zeros and NaN payloads told apart)."""
    return np.ascontiguousarray(a, dtype=float).view(np.int64)


def _assert_same_state(a, b, where: str) -> None:
    """Two geometry states: lengths, point forces and pair wrenches bit for bit, moment arms
    equal."""
    assert np.array_equal(_bits(a.lengths_m), _bits(b.lengths_m)), where
    assert np.array_equal(a.moment_arms.toarray(), b.moment_arms.toarray()), where
    for field in ("point_force_per_tension", "pair_wrench_per_tension"):
        same = np.array_equal(_bits(getattr(a, field)), _bits(getattr(b, field)))
        assert same, f"{where}: {field}"


@pytest.mark.parametrize("case", ["special", "cylinder", "ellipsoid", "planar"])
def test_compiled_paths_equal_the_reference_on_the_wrap_cases(case):
    """The test models of tests/wrap_cases.py: every quadrant of a cylinder and an ellipsoid,
    an inactive surface, ranges, a range whose only point is conditional, two and three wraps
    on one path, a second wrap whose end lies inside it, the ellipsoid's three methods
    (muscles with a sphere or a torus keep the reference path)."""
    from wrap_cases import load_case, planar_poses, random_poses

    model = load_case(case).model
    compiled, reference = MuscleGeometry(model), MuscleGeometry(model, compiled=False)
    assert compiled._compiled is not None, case
    poses = planar_poses() if case == "planar" else random_poses()
    for k, pose in enumerate(poses):
        q = model.configuration(pose)
        a, b = compiled.at(Frame(model, q)), reference.at(Frame(model, q))
        where = f"wrap case {case!r}, pose {k}"
        _assert_same_state(a, b, where)


def test_kernels_are_cached_beside_their_modules():
    """The kernels used above were written to the cache folder ``clear_stale_kernels`` keeps,
    with the digest of their sources (or the folder cannot be written: nothing to check)."""
    import os

    from pedspine.compiled import KERNEL_CACHE, PACKAGE

    cache = PACKAGE / KERNEL_CACHE
    if not os.access(PACKAGE / "muscles" / "wrapping", os.W_OK):
        pytest.skip("the installed package's folder cannot be written: numba caches elsewhere")
    geometry = MuscleGeometry(Model.shipped("adult_female"))
    geometry.at(Frame(geometry.model, geometry.model.configuration({})))
    names = {p.name.split("-")[0] for p in cache.glob("*.nbi")}
    assert "batched.scatter_paths_kernel" in names, sorted(names)
    assert (cache / "kernel_sources.sha256").read_text().strip(), "no digest beside the kernels"


def _segments(n: int, seed: int) -> list[tuple]:
    rng = np.random.default_rng(seed)
    return [
        (tuple(rng.normal(size=3) * 0.08), tuple(rng.normal(size=3) * 0.08), int(k % 7))
        for k in range(n)
    ]


def _kernel_results(segments) -> list:
    """cylinder and ellipsoid kernels on the segments, as JSON-able floats."""
    quadrants = [(0, 0)] + [(a, s) for a in range(3) for s in (-1, 1)]
    out = []
    for k, (p1, p2, q) in enumerate(segments):
        axis, sign = quadrants[q]
        c = cylinder_kernel(p1, p2, 0.03, 0.2, axis, sign, bool(k % 2))
        e = ellipsoid_kernel(p1, p2, (0.05, 0.03, 0.04), axis, sign, k % 3, True)
        for r in (c, e):
            out.append([int(r[0]), *r[1], *r[2], float(r[3]), *np.asarray(r[4]).ravel().tolist()])
    return out


SCRIPT = """
import json, sys
sys.path.insert(0, {tests!r})
from test_compiled_wrapping import _kernel_results, _segments
print(json.dumps(_kernel_results(_segments({n}, {seed}))))
"""


def test_kernels_round_as_the_same_code_run_by_python():
    """The compiled cylinder and ellipsoid kernels give the floats the same functions give
    run as plain Python (NUMBA_DISABLE_JIT=1): no fast-math, no fused multiply-adds."""
    n, seed = 400, 5
    compiled = _kernel_results(_segments(n, seed))
    env = {**os.environ, "NUMBA_DISABLE_JIT": "1"}
    script = SCRIPT.format(tests=os.path.dirname(__file__), n=n, seed=seed)
    done = subprocess.run(
        [sys.executable, "-c", script], env=env, capture_output=True, text=True, check=True
    )
    python = json.loads(done.stdout)
    wrapped = sum(r[0] >= 2 for r in compiled)
    assert wrapped > 100, f"only {wrapped} of {len(compiled)} segments wrap"
    for k, (a, b) in enumerate(zip(compiled, python, strict=True)):
        assert np.array_equal(a, b, equal_nan=True), f"segment {k // 2} ({'ce'[k % 2]})"


def test_pairwise_sum_is_numpys():
    from numba import njit

    from pedspine.muscles.wrapping.vectors import pairwise_sum, sum_stack

    total = njit(lambda a: pairwise_sum(a, 0, a.shape[0], sum_stack()))
    rng = np.random.default_rng(3)
    for n in [0, 1, 7, 8, 9, 16, 127, 128, 129, 130, 255, 1000, 1500]:
        a = rng.normal(size=n) * 10.0 ** rng.uniform(-3, 3, size=n)
        assert total(a) == np.sum(a), f"{n} terms"


def test_stale_kernels_are_cleared(tmp_path):
    (tmp_path / "muscles" / "wrapping" / "__pycache__").mkdir(parents=True)
    source = tmp_path / "muscles" / "wrapping" / "kernel.py"
    source.write_text("x = 1\n")
    (tmp_path / "compiled.py").write_text("")
    cached = tmp_path / "muscles" / "wrapping" / "__pycache__" / "kernel.f-1.py311.nbi"
    cached.write_text("machine code")
    assert clear_stale_kernels(tmp_path) and not cached.exists()  # no digest yet: cleared
    cached.write_text("machine code")
    assert not clear_stale_kernels(tmp_path) and cached.exists()  # sources unchanged: kept
    source.write_text("x = 2\n")
    assert clear_stale_kernels(tmp_path) and not cached.exists()  # a source changed


def test_tangency_test_skips_arc_cosines_only_where_the_cosines_decide():
    """The cylinder refinement's tangency test (cylinder._off_tangent) answers as
    ``|acos a - acos b| > tolerance`` does, compiled and as Python, at cosine pairs spread
    over [-1, 1], pairs within a few margins of the tolerance, NaN and |cosine| > 1."""
    import math

    from numba import njit

    from pedspine.muscles.wrapping import cylinder

    tol = cylinder.TANGENCY_TOLERANCE_RAD
    rng = np.random.default_rng(11)
    a = rng.uniform(-1.0, 1.0, 4000)
    near = a + rng.choice([-1.0, 1.0], a.size) * (
        tol + rng.uniform(-5.0, 5.0, a.size) * cylinder.COSINE_MARGIN
    )
    b = np.r_[rng.uniform(-1.0, 1.0, 4000), near]
    a = np.r_[a, a]
    a = np.r_[a, [math.nan, 0.5, 1.0 + 1e-15, -1.0 - 1e-15, 1.0, -1.0]]
    b = np.r_[b, [0.5, math.nan, 0.5, 0.9, 1.0 - 2 * tol, -1.0 + tol]]

    def arc_cosine(x):
        return math.acos(x) if -1.0 <= x <= 1.0 else math.nan

    compiled = njit(cylinder._off_tangent)
    skipped = 0
    for x, y in zip(a.tolist(), b.tolist(), strict=True):
        expected = abs(arc_cosine(x) - arc_cosine(y)) > tol
        skipped += abs(x - y) > tol + cylinder.COSINE_MARGIN
        assert cylinder._off_tangent(x, y) == expected, (x, y)
        assert compiled(x, y) == expected, (x, y)
    assert skipped > 1000, f"only {skipped} pairs decided by their cosines"


def test_the_kernels_work_arrays_carry_nothing_from_one_call_to_the_next():
    """One geometry reuses its kernel's work arrays call after call (per thread): the cyclist at
    seeded poses visited forwards, then backwards, and by a fresh geometry each, gives the
    same bits; a pickled geometry (how a process pool receives a solver) too."""
    import pickle

    model = _models()["cyclistFullBodyMuscle"]
    poses = _poses(model)[:6]
    reused = MuscleGeometry(model)
    forwards = [reused.at(Frame(model, q)) for q in poses]
    backwards = [reused.at(Frame(model, q)) for q in reversed(poses)][::-1]
    copied = pickle.loads(pickle.dumps(reused))
    for k, q in enumerate(poses):
        fresh = MuscleGeometry(model).at(Frame(model, q))
        where = f"cyclistFullBodyMuscle, pose {k} (seed {POSE_SEED})"
        _assert_same_state(forwards[k], fresh, f"{where}, forwards")
        _assert_same_state(backwards[k], fresh, f"{where}, backwards")
        _assert_same_state(copied.at(Frame(copied.model, q)), fresh, f"{where}, unpickled")
