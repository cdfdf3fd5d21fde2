"""A one-page model card (Markdown) of a built pediatric model, measured on its own files."""

from __future__ import annotations

import xml.etree.ElementTree as ET
from collections import Counter

from ..anatomy import muscle_taxon
from ..model import Model
from . import alignment, segments
from .recipe import Recipe

CHOICES = (
    "Segment lengths are distances between the model's joint centres (thigh: hip-knee, shank: "
    "knee-ankle, upper arm: shoulder-elbow, forearm: elbow-wrist; `tables/pediatric_segments.csv`);"
    " trunk + head + neck is the vertex marker's height above the mid-hip point. Every trunk body "
    "(vertebrae, ribs, sternum, shoulder girdle, pelvis, head-neck) takes one length factor.",
    "The hand has no distal landmark: its base length is de Leva's (1996) wrist-dactylion 3 "
    "fraction of the base stature.",
    "The foot is not in Table A1: it scales with the stature ratio, and the subtalar joint moves "
    "down so that the stature closes (Table A1 leaves a higher ankle than the base model's).",
    "Segment masses: Table A2's fractions normalised to sum to one, each shared among the "
    "segment's bodies as in the base model; inertias follow mass and length squared.",
    "Boys: segment CoM and transverse (mediolateral) radii of gyration as Table A3, CoM measured "
    "from the proximal end; girls keep the base model's (the paper has no data).",
    "Alignment: the sacral endplate is defined by two markers at the sacral slope (no bone "
    "geometry); legs, arms and head keep their ground orientation in the neutral pose.",
    "Wrapping: the muscles that wrap in the base model (the arms' triceps, anconeus, supinator, "
    "biceps and brachioradialis; transversus TR2-TR5) keep their wrap surfaces, which scale with "
    "their bodies as OpenSim's ScaleTool scales them (`pedspine.osim.scale`); their lengths, "
    "moment "
    "arms and forces are the wrapped paths' as OpenSim 4.6 computes them (docs/wrapping.md). The "
    "arm muscles take Table A5's Overall factor, the transversus RA,IO,EO's (tables/SOURCES.md).",
    "Muscle fibre and tendon slack lengths follow the path length ratio at the neutral pose "
    "(wrapped lengths for the wrapping muscles); "
    "maximum forces follow Table A5 (`pedspine.models.strength`): areas per side at 100 N/cm², "
    "ES, MF and PM counted where their muscle fibres cross a level's mid-vertebra plane, QL where "
    "its path does; all four meet Table A5 at L3-L5 exactly, every other group takes its factor.",
)


def _table(header: tuple[str, ...], rows) -> list[str]:
    out = ["| " + " | ".join(header) + " |", "|" + "---|" * len(header)]
    out += ["| " + " | ".join(str(c) for c in row) + " |" for row in rows]
    return out


def _lengths(model: Model, recipe: Recipe) -> list[str]:
    now = segments.measure_lengths(model)
    rows = [
        (k, f"{f:.3f}", f"{f * recipe.stature_m:.4f}", f"{now[k]:.4f}")
        for k, f in recipe.length_fractions.items()
        if k in now
    ]
    return _table(("segment", "Table A1 fraction", "target (m)", "model (m)"), rows)


def urdf_link_masses_kg(urdf_text: str) -> dict[str, float]:
    """Link name -> ``<inertial><mass value>`` of a URDF (links without one are left out)."""
    root = ET.fromstring(urdf_text)
    out = {}
    for link in root.iter("link"):
        mass = link.find("inertial/mass")
        if mass is not None:
            out[link.get("name")] = float(mass.get("value"))
    return out


def _masses(urdf_text: str, recipe: Recipe) -> list[str]:
    masses = urdf_link_masses_kg(urdf_text)
    rows = []
    for seg, target in segments.segment_masses_kg(recipe).items():
        side = segments.segment_sides(seg)[0]
        got = sum(masses.get(b, 0.0) for b in segments.segment_bodies(seg, side))
        rows.append((seg + (" (one side)" if side else ""), f"{target:.3f}", f"{got:.3f}"))
    return _table(("segment", "target (kg)", "model (kg)"), rows)


def _alignment(model: Model, recipe: Recipe) -> list[str]:
    got = alignment.measure(model)
    want = {
        **recipe.segmental_deg,
        "PT": recipe.pelvic_tilt_deg,
        "SS": recipe.sacral_slope_deg,
        "PI": recipe.pelvic_incidence_deg,
    }
    return _table(
        ("angle", "Table A4 (deg)", "model (deg)"),
        [(k, f"{v:.2f}", f"{got[k]:.2f}") for k, v in want.items()],
    )


def _muscles(model: Model) -> list[str]:
    count: Counter[str] = Counter()
    force: Counter[str] = Counter()
    for m in model.sidecar.muscles:
        group = muscle_taxon(m.name).group
        count[group] += 1
        force[group] += m.max_isometric_force_N
    rows = [(g, count[g], f"{force[g]:.0f}") for g in sorted(count)]
    table = _table(("group", "fascicles", "sum of maximum forces (N)"), rows)
    wrapping = sorted(m.name for m in model.sidecar.muscles if m.wraps)
    surfaces = Counter(s.kind for s in model.sidecar.wrap_surfaces)
    kinds = ", ".join(f"{n} {k}{'s' if n > 1 else ''}" for k, n in sorted(surfaces.items()))
    note = (
        f"{len(wrapping)} muscles wrap, over {sum(surfaces.values())} wrap surfaces ({kinds}): "
        + ", ".join(wrapping)
        + "."
        if wrapping
        else "No muscle wraps."
    )
    return [*table, "", note, "", *_actuators(model)]


def _actuators(model: Model) -> list[str]:
    """The model's own coordinate actuators, or a line saying there are none."""
    actuators = model.sidecar.coordinate_actuators
    if not actuators:
        return ["No coordinate actuators."]
    unit = {c.name: "N·m" if c.motion == "rotational" else "N" for c in model.sidecar.coordinates}
    rows = [
        (
            a.name,
            a.coordinate,
            f"{a.optimal_force:.1f} {unit[a.coordinate]}",
            f"[{a.min_control:g}, {a.max_control:g}]",
        )
        for a in actuators
    ]
    note = (
        "Coordinate actuators (the model's own, from its source; static optimisation uses "
        "them as OpenSim does: torque = optimal force x control, cost control^2; "
        "docs/base_models.md):"
    )
    header = ("actuator", "coordinate", "optimal force", "control bounds")
    return [note, "", *_table(header, rows)]


def _symmetry(recipe: Recipe) -> list[str]:
    """The card's paragraph on a left-right symmetric model (none for the others)."""
    if not recipe.symmetric:
        return []
    return [
        "Left-right symmetric: the base model's left half replaced by the mirror image of its "
        "right half and its midline made symmetric; left coordinates keep the source's signs "
        "(the build report's change 'left-right symmetry' says how far the left half moved; "
        'docs/spine_alignment.md, "Symmetric models").',
        "",
    ]


def model_card(model: Model, urdf_text: str, recipe: Recipe) -> str:
    """The card's Markdown text; ``model`` is the built model loaded from its URDF + sidecar."""
    lines = [
        f"# {model.name}: {recipe.sex}, {recipe.age_years:g} years",
        "",
        f"Stature {recipe.stature_m:.4f} m, body mass {recipe.mass_kg:.3f} kg "
        f"(model: {model.total_mass_kg():.3f} kg). Built by pedspine from the adult "
        f"{recipe.sex} base model with the reference paper's §2.2 (Schmid et al. 2020): "
        f"{recipe.basis}.",
        "",
        f"{len(model.sidecar.muscles)} muscles, {len(model.independent_coordinates)} "
        "independent coordinates. Files: URDF + sidecar (pedspine), the same model as .osim "
        "(OpenSim 4.x), the build report (JSON and text).",
        "",
        *_symmetry(recipe),
        "## Segment lengths",
        *_lengths(model, recipe),
        "",
        "## Segment masses",
        *_masses(urdf_text, recipe),
        "",
        "## Sagittal alignment at the neutral pose",
        *_alignment(model, recipe),
        "",
        "## Muscles",
        *_muscles(model),
        "",
        "## Choices",
        *(f"- {c}" for c in CHOICES),
        "",
    ]
    return "\n".join(lines)


def spine_section(model: Model, curves=()) -> str:
    """The card's section on a subject's spine (``curves``: the given scoliotic curves), as
    the model measures itself back (:func:`pedspine.models.spine_measures.measure_spine`)."""
    from .spine_measures import measure_spine

    m = measure_spine(model, curves)
    offsets = (m.c7_coronal_offset_m, m.c7_sagittal_offset_m)
    coronal_mm, sagittal_mm = (round(v * 1000, 2) + 0.0 for v in offsets)  # no "-0.00"
    rows = [(f"{c.upper_end}-{c.lower_end} (apex {c.apex})", f"{c.cobb_deg:.2f}", c.convex_side,
             f"{c.apical_rotation_deg:.2f}") for c in m.curves]  # fmt: skip
    lines = [
        "## The spine, measured back",
        "",
        f"T4-T12 kyphosis {m.thoracic_kyphosis_deg:.2f} deg, L1-S1 lordosis "
        f"{m.lumbar_lordosis_deg:.2f} deg (lateral view); C7/T1 plumb line "
        f"{coronal_mm:+.2f} mm to the right of and "
        f"{sagittal_mm:+.2f} mm in front of the L5/S1 joint centre "
        "(docs/spine_alignment.md).",
        "",
    ]
    if rows:
        lines += _table(("curve", "Cobb angle (deg)", "convex side", "apical rotation (deg)"),
                        rows)  # fmt: skip
        lines.append("")
    return "\n".join(lines)
