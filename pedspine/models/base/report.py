"""Build report of a base model: what it is made of, what it measures, what was changed."""

from __future__ import annotations

from collections import Counter
from typing import Any

import numpy as np

from ...anatomy import bodies_of, body_side, is_trunk_body, landmarks
from ...model import Model
from ...muscles.geometry import MuscleGeometry
from ...osim.convert import Conversion
from ...osim.reader import OsimModel
from ...version import __version__
from .measure import Standing, landmark_point
from .merge import Change
from .subject import LEG_SEGMENTS, Subject

#: |moment arm| (m or m/m) above which a muscle counts as actuating a coordinate: 0.1 mm, at
#: which a 1000 N muscle gives 0.1 N·m. With the wrapping arm muscles the biceps' moment arms
#: about the left forearm rotation are a few micrometres of either sign at the neutral pose
#: (2.6e-6 m male, -8.7e-6 m female): they cannot turn the forearm, which has no pronator
ACTUATING_MOMENT_ARM = 1e-4
GROUND_COORDINATES = (
    "pelvis_tilt",
    "pelvis_list",
    "pelvis_rotation",
    "pelvis_tx",
    "pelvis_ty",
    "pelvis_tz",
)


def reserve_actuated(model: Model) -> list[dict[str, str]]:
    """Independent coordinates the muscles cannot actuate both ways (at the neutral pose), with
    the reason: no muscle crosses them, or every muscle that does pulls the same way."""
    arms = MuscleGeometry(model).at(model.pose()).moment_arms.tocsc()
    muscles = [m.name for m in model.sidecar.muscles]
    out = []
    for k, c in enumerate(model.independent_coordinates):
        col = arms[:, k].toarray().ravel()
        pos = np.flatnonzero(col > ACTUATING_MOMENT_ARM)
        neg = np.flatnonzero(col < -ACTUATING_MOMENT_ARM)
        if len(pos) and len(neg):
            continue
        if c in GROUND_COORDINATES:
            reason = "pelvis in ground: carried by the floor point actuators (or external loads)"
        elif not (len(pos) or len(neg)):
            reason = "no muscle crosses it"
        else:
            one_way = pos if len(pos) else neg
            reason = "its muscles all pull one way (" + ", ".join(muscles[i] for i in one_way) + ")"
        out.append({"coordinate": c, "reason": reason})
    return out


#: report segment -> segment of ``tables/segments.csv`` / ``segment_landmarks.csv``
SEGMENTS = {
    "head": "head_neck",
    "trunk": "trunk",
    "upper_arm": "upper_arm",
    "forearm": "forearm",
    "hand": "hand",
    "thigh": "thigh",
    "shank": "shank",
    "foot": "foot",
}


def segment_table(model: Model, masses: dict[str, float]) -> dict[str, dict[str, object]]:
    """Length (m, between the landmarks of ``tables/segment_landmarks.csv``) and mass (kg) of
    each segment at the neutral pose; limbs are the right side, the trunk is every body of the
    upper trunk and the lower trunk + pelvis (all but head and limbs)."""
    q = model.pose()
    x = model.body_placements(q)
    mk = model.marker_positions(q)
    out = {}
    for key, seg in SEGMENTS.items():
        if seg == "trunk":
            bodies = tuple(b for b in masses if is_trunk_body(b))
        else:
            bodies = tuple(b for b in bodies_of(seg) if body_side(b) in ("r", ""))
        ends = landmarks(seg).endpoints("r")
        out[key] = {
            "length_m": None
            if ends is None
            else float(
                np.linalg.norm(landmark_point(ends[0], x, mk) - landmark_point(ends[1], x, mk))
            ),
            "endpoints": None if ends is None else list(ends),
            "mass_kg": float(sum(masses[b] for b in bodies)),
            "bodies": "all but head and limbs" if seg == "trunk" else list(bodies),
        }
    return out


def build_report(
    name: str,
    source: OsimModel,
    subject: Subject,
    changes: list[Change],
    conversion: Conversion,
    model: Model,
    st: Standing,
) -> dict[str, Any]:
    """The build report of the model ``name`` built from ``source`` for ``subject`` with
    ``changes``, converted as ``conversion`` and measured on ``model`` (that conversion loaded)
    standing as ``st``."""
    side = conversion.sidecar
    muscles = Counter((m["group"], m["side"]) for m in side["muscles"])
    groups: dict[str, dict[str, int]] = {}
    for (g, s), n in sorted(muscles.items()):
        groups.setdefault(g, {})[s] = n
    bodies = source.bodies
    conv = conversion.report
    return {
        "model": name,
        "builder": f"pedspine {__version__}",
        "source": side["source"],
        "subject": subject.to_dict(),
        "counts": {
            "bodies": len(bodies),
            "independent_coordinates": len(model.independent_coordinates),
            "locked_coordinates": conv["counts"]["locked_coordinates"],
            "pinocchio_nq": int(model.pin_model.nq),
            "muscles": len(side["muscles"]),
        },
        "muscles_per_group_and_side": groups,
        "total_mass_kg": model.total_mass_kg(),
        "stature_m": st.stature_m,
        "segment_lengths_m": {
            k: {
                "model": st.lengths_m[k],
                "de_leva_row": LEG_SEGMENTS[k][0],
                "endpoints_in_model": LEG_SEGMENTS[k][1],
            }
            for k in LEG_SEGMENTS
        },
        "segments": segment_table(model, {n: b.mass_kg for n, b in bodies.items()}),
        "body_masses_kg": {n: b.mass_kg for n, b in bodies.items()},
        "reserve_actuated_coordinates": reserve_actuated(model),
        "approximations": conv["approximated_joints"],
        "changes": [c.to_dict() for c in changes],
    }


def report_text(report: dict[str, Any]) -> str:
    """Human-readable form of a build report."""
    s = report["subject"]
    c = report["counts"]
    lines = [
        f"pedspine base model {report['model']} ({report['builder']})",
        f"  from {report['source']['file']}",
        f"  subject: {s['sex']}, stature {s['stature_m']:.4f} m, mass {s['mass_kg']:.3f} kg",
        f"    ({s['basis']})",
        f"  measured: stature {report['stature_m']:.4f} m, mass {report['total_mass_kg']:.3f} kg",
        f"  bodies {c['bodies']}, independent coordinates {c['independent_coordinates']} "
        f"({c['locked_coordinates']} locked), muscles {c['muscles']}",
        "  segment lengths (m): "
        + ", ".join(f"{k} {v['model']:.4f}" for k, v in report["segment_lengths_m"].items()),
        "  segments (right side; length m, mass kg): "
        + ", ".join(
            f"{k} {'-' if v['length_m'] is None else format(v['length_m'], '.4f')}/"
            f"{v['mass_kg']:.3f}"
            for k, v in report["segments"].items()
        ),
        "  muscles per group (r/l/none): "
        + ", ".join(
            f"{g} {'/'.join(str(n.get(x, 0)) for x in ('r', 'l', 'none'))}"
            for g, n in report["muscles_per_group_and_side"].items()
        ),
        "  left to reserve torques:",
    ]
    for r in report["reserve_actuated_coordinates"]:
        lines.append(f"    {r['coordinate']}: {r['reason']}")
    lines.append(f"  changes to the sources ({len(report['changes'])}):")
    for ch in report["changes"]:
        lines.append(f"    {ch['kind']} {ch['name']}: {ch['action']} - {ch['reason']}")
    return "\n".join(lines) + "\n"
