"""A child's trial from markers alone (issue 20): a 10-year-old boy of his own size (male_10 with
its legs, arms and trunk scaled by known factors) stands, then walks with the trunk following
the spine rhythm; from his markers with 1 mm noise, OpenSim's ScaleTool semantics recover the
size starting from male_10, and IK on the scaled model through the rhythm recovers the angles.
"""

from __future__ import annotations

import numpy as np
import pytest
from conftest import REPO
from motion_data import DATA
from test_spine_rhythm import (
    FOREARM_ROTATIONS,
    NOISE_M,
    TARGET_RMS_DEG,
    ik_setup,
    synthetic_trial,
)

from pedspine.motion.inverse_kinematics import inverse_kinematics
from pedspine.motion.marker_set import place_marker_set, read_marker_set
from pedspine.motion.scale_tool import loaded_model, scale_osim, scale_tool
from pedspine.motion.setup import Measurement, ScaleSetup
from pedspine.motion.spine_rhythm import with_spine_rhythm
from pedspine.motion.trc import MarkerTrajectories, trc_text
from pedspine.osim import read_osim

CHILD = "male_10"
#: the subject's own proportions: each group of bodies scaled by its factor from male_10
TRUE_FACTORS = {"legs": 1.08, "arms": 1.05, "trunk": 1.04}
LEG_BODIES = ("femur", "tibia", "patella", "talus", "calcn", "toes")
ARM_BODIES = ("humerus", "ulna", "radius", "hand")
#: a ScaleTool measurement per group: marker pairs whose distance only the group's bodies set
#: (the joints between them lie in the group's frames)
MEASUREMENTS = {
    "legs": (("R.Knee.Lat", "R.Ankle.Lat"), ("L.Knee.Lat", "L.Ankle.Lat"),
             ("R.Thigh.Upper", "R.Knee.Lat"), ("L.Thigh.Upper", "L.Knee.Lat")),
    "arms": (("rua", "rdr"), ("lua", "ldr"), ("rlel", "rdu"), ("llel", "ldu")),
    "trunk": (("c7", "s2"), ("rasi", "lasi"), ("c7", "vertex"), ("jug", "s2")),
}  # fmt: skip
STATIC_FRAMES = 20
FACTOR_TOL = 2e-3  # 1 mm noise on distances of 0.2-0.5 m, averaged over 20 frames


def group_of(body: str) -> str:
    stem = body.rsplit("_", 1)[0]
    return "legs" if stem in LEG_BODIES else "arms" if stem in ARM_BODIES else "trunk"


def with_leg_markers(osim):
    legs = [
        m
        for m in read_marker_set(DATA / "gait2354_Scale_MarkerSet.xml")
        if m.body.split("_")[0] in ("femur", "tibia", "calcn")
    ]
    return place_marker_set(osim, legs)


def scaled_by_groups(osim, factors: dict[str, float]):
    """(the model with every body scaled by its group's factor, masses times factor cubed)."""
    body_factors = {b: factors[group_of(b)] for b in osim.bodies}
    masses = {b: body.mass_kg * body_factors[b] ** 3 for b, body in osim.bodies.items()}
    return scale_osim(osim, body_factors, masses)


def scale_setup(static_trc, mass_kg: float, osim) -> ScaleSetup:
    measurements = tuple(
        Measurement(
            name,
            pairs,
            tuple((b, (0, 1, 2)) for b in osim.bodies if group_of(b) == name),
        )
        for name, pairs in MEASUREMENTS.items()
    )
    time_range = (0.0, 1.0)
    return ScaleSetup(
        name="child", mass_kg=mass_kg, model_file=None, marker_set_file=None,
        scaler_apply=True, scaling_order=("measurements",), measurements=measurements,
        manual_scales={}, scale_marker_file=static_trc, scale_time_range_s=time_range,
        preserve_mass_distribution=False, scaled_model_file=None, scale_file=None,
        placer_apply=False, placer_marker_weights={}, placer_coordinate_tasks=(),
        placer_marker_file=None, placer_coordinate_file=None, placer_time_range_s=time_range,
        placer_motion_file=None, placed_model_file=None, path=static_trc,
    )  # fmt: skip


@pytest.fixture(scope="module")
def subject():
    """(male_10 with the leg markers, the subject's model (rhythm written in), his mass)."""
    generic = with_leg_markers(read_osim(REPO / "urdf" / "pediatric" / CHILD / f"{CHILD}.osim"))
    true_osim, _ = scaled_by_groups(generic, TRUE_FACTORS)
    mass = sum(b.mass_kg for b in true_osim.bodies.values())
    _, coupled = scaled_by_groups(with_spine_rhythm(generic), TRUE_FACTORS)
    return generic, coupled, mass


def static_trial(model, folder):
    """The subject standing in the default pose, 20 frames with 1 mm noise, as a .trc."""
    names = [m.name for m in model.sidecar.markers if not m.name.startswith("sacral_endplate")]
    standing = model.marker_positions(model.pose())
    positions = np.array([[standing[n] for n in names]] * STATIC_FRAMES)
    positions += np.random.default_rng(7).normal(0.0, NOISE_M, positions.shape)
    times = np.linspace(0.0, 1.0, STATIC_FRAMES)
    path = folder / "static.trc"
    trc = MarkerTrajectories(tuple(names), times, positions, 20.0, "m", path)
    path.write_text(trc_text(trc), encoding="utf-8")
    return path


def test_a_childs_size_and_walk_are_recovered_from_his_markers(subject, tmp_path):
    """Scale (measurements per group, mass) from male_10 recovers the subject's factors within
    0.2 % and his mass; IK of the walk on the scaled model through the rhythm recovers the
    rotations within 0.5 deg RMS (the forearm rotations within their markers' noise limit).
    Measured: legs 1.0796 (1.08), arms 1.0500 (1.05), trunk 1.0403 (1.04); 0.28 deg RMS."""
    generic, coupled, mass = subject
    result = scale_tool(scale_setup(static_trial(coupled, tmp_path), mass, generic), generic)
    for group, want in TRUE_FACTORS.items():
        got = result.measurement_factors[group]
        assert abs(got - want) < FACTOR_TOL, f"{CHILD}: {group} scaled {got:.4f}, want {want}"
    total = result.model.total_mass_kg()
    assert abs(total - mass) < 1e-9 * mass, f"{CHILD}: {total} kg, want {mass}"
    truth, trc = synthetic_trial(coupled)
    fitted = loaded_model(with_spine_rhythm(result.osim))
    ik = inverse_kinematics(fitted, ik_setup(trc), trc, limits="all")
    coords = fitted.independent_coordinates
    rotational = [
        j
        for j, c in enumerate(coords)
        if fitted.coordinate(c).motion == "rotational" and c not in FOREARM_ROTATIONS
    ]
    error = np.rad2deg(ik.values - truth)[:, rotational]
    rms = float(np.sqrt(np.mean(error**2)))
    assert rms < TARGET_RMS_DEG, f"{CHILD} (scaled) walk: {rms:.3f} deg RMS over the rotations"
