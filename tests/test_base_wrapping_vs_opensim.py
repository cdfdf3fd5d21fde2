"""The 24 wrapping muscles of the base models (triceps, anconeus, supinator, biceps,
brachioradialis on both arms; transversus TR2-TR5 on both sides) in the URDF + sidecar against
the shipped ``.osim`` in OpenSim 4.6: path length within 1e-6 m and the moment arm about every
independent coordinate within 1e-5 m (per rad) at 20 seeded poses of each base model.

The peer is the model's own ``.osim`` (``urdf/base/NAME/NAME.osim``) as the build writes it,
read by OpenSim (``GeometryPath.getLength``, ``Muscle.computeMomentArm``), not by pedspine.
"""

from __future__ import annotations

import numpy as np
import pytest
from conftest import REPO, requires_opensim

from pedspine.frame import Frame
from pedspine.model import Model
from pedspine.muscles.geometry import MuscleGeometry

LENGTH_TOL_M = 1e-6
ARM_TOL_M = 1e-5  # m per rad
N_POSES = 20
POSE_SEED = 19
#: every muscle of the base models that wraps (docs/base_models.md, Wrapping)
WRAPPING = {
    *(f"TR{k}_{s}" for k in range(2, 6) for s in "rl"),
    *(
        f"{m}_{s}"
        for m in ("TRIlong", "TRIlat", "TRImed", "ANC", "SUP", "BIClong", "BICshort", "BRD")
        for s in "rl"
    ),
}
#: wrap-contact muscle-poses the seeded poses must reach for the comparison to mean something
MIN_WRAPPED = 100


def _poses(model: Model) -> list[dict[str, float]]:
    """Seeded uniform poses within every independent coordinate's range."""
    rng = np.random.default_rng(POSE_SEED)
    return [
        {
            c: float(rng.uniform(*model.coordinates[c].range_si))
            for c in model.independent_coordinates
        }
        for _ in range(N_POSES)
    ]


@pytest.mark.parametrize("name", ("adult_male", "adult_female"))
def test_base_models_carry_the_24_wrapping_muscles(name):
    model = Model.shipped(name)
    wrapping = {m.name for m in model.sidecar.muscles if m.wraps}
    assert wrapping == WRAPPING, f"{name}: wrapping muscles {sorted(wrapping ^ WRAPPING)} differ"


#: poses at which every wrapping muscle's moment arm is asked of OpenSim about every coordinate
#: of the model (a coordinate outside the muscle's pattern must give 0 there too)
ALL_COORDINATES_POSES = 3


@requires_opensim
@pytest.mark.opensim
@pytest.mark.slow  # 10 s a model
@pytest.mark.parametrize("name", ["adult_male", "adult_female"])
def test_base_wrapping_muscles_match_opensim(name):
    """Every wrapping muscle's length and moment arms against OpenSim 4.6 on the base model's
    own .osim at seeded poses: about every coordinate of the model at the first
    :data:`ALL_COORDINATES_POSES` poses, after them about the coordinates the muscle crosses
    (the skeleton's pattern) and any pedspine finds nonzero (OpenSim's computeMomentArm, 0.5 ms
    a call, is the cost)."""
    n_poses = N_POSES
    from pedspine.osim.peer import OpenSimPeer

    model = Model.shipped(name)
    peer = OpenSimPeer(REPO / "urdf" / "base" / name / f"{name}.osim")
    geometry = MuscleGeometry(model)
    pattern = geometry.moment_arm_pattern.tolil().rows
    every = range(len(model.independent_coordinates))
    index = {m.name: i for i, m in enumerate(model.sidecar.muscles)}
    theirs = peer.model.getMuscles()
    failures, wrapped, worst_l, worst_r = [], 0, 0.0, 0.0
    for k, pose in enumerate(_poses(model)[:n_poses]):
        q = model.configuration(pose)
        state = geometry.at(Frame(model, q))
        arms = state.moment_arms.toarray()
        peer.set_pose(model.coordinate_values(q))
        wrapped += sum(
            any(w is not None for w in p.wraps)
            for i, p in state.wrapped_paths.items()
            if model.sidecar.muscles[i].name in WRAPPING
        )
        for name_m in sorted(WRAPPING):
            i, om = index[name_m], theirs.get(name_m)
            dl = abs(float(state.lengths_m[i]) - om.getLength(peer.state))
            worst_l = max(worst_l, dl)
            if dl > LENGTH_TOL_M:
                failures.append(f"pose {k} {name_m}: length off by {dl:.3g} m")
            asked = every
            if k >= ALL_COORDINATES_POSES:
                asked = sorted(set(pattern[i]) | set(np.flatnonzero(arms[i])))
            for j in asked:
                c = model.independent_coordinates[j]
                r = om.computeMomentArm(peer.state, peer.coordinates[c])
                worst_r = max(worst_r, abs(r - arms[i, j]))
                if abs(r - arms[i, j]) > ARM_TOL_M:
                    failures.append(f"pose {k} {name_m} {c}: {arms[i, j]:.6g} vs OpenSim {r:.6g}")
    print(f"{name}: worst length {worst_l:.3g} m, moment arm {worst_r:.3g} m, wrapped {wrapped}")
    needed = MIN_WRAPPED * n_poses // N_POSES
    assert wrapped >= needed, f"{name}: only {wrapped} wrapped muscle-poses in {n_poses} poses"
    assert not failures, f"{name}: {len(failures)} differences: " + "; ".join(failures[:5])


#: written numbers have 12 significant digits (pedspine.number_text)
RATIO_REL_TOL = 1e-9
#: the straight-line ratio must differ by more than this for some muscle (else the test below
#: could not tell wrapped from straight lengths)
DISTINCT_RATIO = 1e-3


@pytest.mark.parametrize("sex, age", (("male", 10), ("female", 16)))
def test_pediatric_fibre_lengths_scale_with_wrapped_lengths(sex, age):
    """A wrapping muscle's optimal fibre and tendon slack lengths in a pediatric model are the
    base model's times the ratio of its wrapped path lengths at the neutral pose (as OpenSim's
    ScaleTool scales them with the path length it computes, wrapping included), not of the
    straight lines through its points."""
    base = Model.shipped(f"adult_{sex}")
    child = Model.shipped(f"{sex}_{age:02d}")

    def lengths(model: Model, wrapping: bool) -> dict[str, float]:
        state = MuscleGeometry(model, wrapping=wrapping).at(model.pose(), with_moment_arms=False)
        return {
            m.name: float(v) for m, v in zip(model.sidecar.muscles, state.lengths_m, strict=True)
        }

    wb, wc = lengths(base, True), lengths(child, True)
    wrapped = {n: wc[n] / wb[n] for n in WRAPPING}
    sb, sc = lengths(base, False), lengths(child, False)
    straight = {n: sc[n] / sb[n] for n in WRAPPING}
    ours = {m.name: m for m in child.sidecar.muscles}
    theirs = {m.name: m for m in base.sidecar.muscles}
    for n in sorted(WRAPPING):
        for what in ("optimal_fiber_length_m", "tendon_slack_length_m"):
            got = getattr(ours[n], what) / getattr(theirs[n], what)
            assert got == pytest.approx(wrapped[n], rel=RATIO_REL_TOL), (
                f"{child.name} {n}: {what} x {got:.9f}, wrapped path ratio {wrapped[n]:.9f}, "
                f"straight {straight[n]:.9f}"
            )
    assert max(abs(wrapped[n] - straight[n]) for n in WRAPPING) > DISTINCT_RATIO
