"""Clinical parameters of a scoliosis -> per-level lateral bending and axial rotation (issue 21).

A **curve** is given as a radiologist reports it: the upper and lower end vertebrae (T1-L5, the
upper one cranial), the apex vertebra (strictly between them), the Cobb angle (0-90 deg), the
convex side ("right" or "left") and the apical vertebral rotation (deg, towards the convex side,
as the vertebral bodies of idiopathic curves turn; -90 to 90). Several curves may be given
(e.g. a right thoracic and a left lumbar one) if they share no level (they may share an end
vertebra). Input files: TOML (``[[curve]]`` tables) or CSV (one curve per row), with the columns
of :data:`COLUMNS`; each is checked before any work (:class:`~pedspine.exceptions.SpineInputError`
naming the file, row and column).

**Distribution rule: a geometric assumption, not a literature rule** (no citable rule for
distributing a Cobb angle over the levels was found in this session; ``docs/spine_alignment.md``):

- lateral bending: an **equal share per level** between the end vertebrae (the frontal
  projection of the curve is a circular arc): every level of the curve gets the same LB, of the
  sign that makes the curve convex to the given side;
- axial rotation: the vertebrae's rotation in the transverse plane rises **linearly** from 0 at
  each end vertebra to the apical rotation at the apex (the apex is the most rotated vertebra
  and the end vertebrae are neutral, as the Scoliosis Research Society's terminology defines
  them); a level's AR is the difference of its two vertebrae's rotations.

The two amplitudes of each curve are then scaled so that the model, measured as a radiologist
would (:mod:`.spine_measures`: endplate lines on the frontal projection, the apex's transverse
rotation), shows exactly the given Cobb angle and apical rotation despite the sagittal curves
(kyphosis, lordosis) the levels already have: the rule fixes the shape, the measure the size.
**Compensation** (:func:`curve_offsets_deg` with ``offsets_m``, as :func:`pedspine.load_model`
builds every scoliosis; a geometric rule, pedspine's choice): a standing patient keeps the head
over the pelvis with the gaze level. The levels outside every curve bend laterally to do so,
by an equal share per level in each of two regions, the levels below the lowest curve (down to
L5/S1) and those above the highest (up to T1/T2), the two amounts solved with the curves so that
the C7/T1 joint centre lies over the L5/S1 one (C7 plumb line on the centre sacral vertical
line) and T1's endplate line is level on the postero-anterior view (the head, which keeps its
ground orientation, then sits straight on it). A curve from T1 has no levels above: only the
plumb line is met. The compensating levels keep AR = 0; the compensation is reported in the
model card's change list. The geometry (each vertebra's joint-to-joint vector in its own
frame, :func:`vertebra_offsets_m`) is the straight shipped model's of the age: alignment turns
joint frames and does not move joint centres in their bodies, and the spine's segments scale
alike, so the built model meets both conditions (measured: C7/T1 within 1e-9 mm).
"""

from __future__ import annotations

import csv
import itertools
import math
import numbers
from collections.abc import Iterable, Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from ..exceptions import SpineInputError, close_names
from .alignment import rotation_x, rotation_y, rotation_z
from .spine_measures import (
    axial_rotation_deg,
    endplate_tilt_deg,
    signed_cobb_deg,
    toward_convexity,
)

#: vertebrae a curve may name, cranial to caudal
VERTEBRAE = tuple(f"T{i}" for i in range(1, 13)) + tuple(f"L{i}" for i in range(1, 6))
SIDES = ("right", "left")
COLUMNS = ("upper_end", "lower_end", "apex", "cobb_deg", "convex_side", "apical_rotation_deg")
COBB_RANGE_DEG = (0.0, 90.0)
ROTATION_RANGE_DEG = (-90.0, 90.0)
#: the scaled amplitudes meet the Cobb angle and apical rotation to this (deg)
SOLVE_TOL_DEG = 1e-9


@dataclass(frozen=True)
class Curve:
    """One curve of a scoliosis (module docstring).

    Attributes:
        upper_end, lower_end, apex: vertebrae ("T5", "T12", "T8").
        cobb_deg: Cobb angle (deg, 0-90).
        convex_side: "right" or "left".
        apical_rotation_deg: the apex vertebra's axial rotation towards the convex side (deg).
    """

    upper_end: str
    lower_end: str
    apex: str
    cobb_deg: float
    convex_side: str
    apical_rotation_deg: float = 0.0

    @property
    def vertebrae(self) -> tuple[str, ...]:
        """The curve's vertebrae, upper end to lower end."""
        i, j = VERTEBRAE.index(self.upper_end), VERTEBRAE.index(self.lower_end)
        return VERTEBRAE[i : j + 1]

    @property
    def levels(self) -> tuple[str, ...]:
        """The curve's intervertebral levels ("T5/T6" ... "T11/T12"), cranial to caudal."""
        v = self.vertebrae
        return tuple(f"{a}/{b}" for a, b in itertools.pairwise(v))

    @property
    def sign(self) -> float:
        """+1 for a curve convex right, -1 for left."""
        return 1.0 if self.convex_side == "right" else -1.0

    def label(self) -> str:
        """Short name, e.g. ``R40T5-T12``."""
        return f"{self.convex_side[0].upper()}{self.cobb_deg:g}{self.upper_end}-{self.lower_end}"


# --- input checks -------------------------------------------------------------------------------


def _vertebra(row: Mapping[str, object], column: str, where: str) -> str:
    value = row.get(column)
    if value not in VERTEBRAE:
        raise SpineInputError(
            f"{where}, column {column}",
            value,
            f"a vertebra of {VERTEBRAE[0]}-{VERTEBRAE[-1]}",
            close_names(str(value), list(VERTEBRAE)),
        )
    return str(value)


def _number(row: Mapping[str, object], column: str, where: str, bounds, what: str) -> float:
    value = row.get(column)
    if isinstance(value, str):
        try:
            value = float(value)
        except ValueError:
            pass
    ok = isinstance(value, numbers.Real) and not isinstance(value, bool)
    if not ok or not (bounds[0] <= float(value) <= bounds[1]):  # NaN fails too
        raise SpineInputError(
            f"{where}, column {column}",
            row.get(column),
            f"{what} from {bounds[0]:g} to {bounds[1]:g} deg",
        )
    return float(value)


def _order(curve: Curve, where: str) -> None:
    i, j = VERTEBRAE.index(curve.upper_end), VERTEBRAE.index(curve.lower_end)
    k = VERTEBRAE.index(curve.apex)
    if not i < j:
        raise SpineInputError(
            f"{where}, columns upper_end/lower_end",
            f"{curve.upper_end}-{curve.lower_end}",
            "the upper end vertebra cranial to the lower one (e.g. T5-T12)",
        )
    if not i < k < j:
        raise SpineInputError(
            f"{where}, column apex",
            curve.apex,
            f"a vertebra strictly between {curve.upper_end} and {curve.lower_end}",
        )


def check_curve(row: Mapping[str, object], where: str) -> Curve:
    """One curve from a row (column -> value), or :class:`SpineInputError` naming ``where``."""
    unknown = [k for k in row if k not in COLUMNS]
    if unknown:
        raise SpineInputError(
            f"{where}, column {unknown[0]}",
            unknown[0],
            f"one of the columns {', '.join(COLUMNS)}",
            close_names(str(unknown[0]), list(COLUMNS)),
        )
    side = row.get("convex_side")
    if side not in SIDES:
        raise SpineInputError(
            f"{where}, column convex_side", side, "'right' or 'left'", close_names(str(side), SIDES)
        )
    rot = row.get("apical_rotation_deg", 0.0)
    rot = 0.0 if rot in ("", None) else rot
    curve = Curve(
        upper_end=_vertebra(row, "upper_end", where),
        lower_end=_vertebra(row, "lower_end", where),
        apex=_vertebra(row, "apex", where),
        cobb_deg=_number(row, "cobb_deg", where, COBB_RANGE_DEG, "a Cobb angle"),
        convex_side=str(side),
        apical_rotation_deg=_number(
            {"apical_rotation_deg": rot},
            "apical_rotation_deg",
            where,
            ROTATION_RANGE_DEG,
            "an apical rotation",
        ),
    )
    _order(curve, where)
    return curve


def check_curves(rows: Iterable[Mapping[str, object]], source: str = "spine") -> tuple[Curve, ...]:
    """Every curve checked (:func:`check_curve`; ``source`` names the input in messages), and
    no two sharing a level."""
    curves = tuple(check_curve(r, f"{source} row {i}") for i, r in enumerate(rows, start=1))
    seen: dict[str, int] = {}
    for i, c in enumerate(curves, start=1):
        for level in c.levels:
            if level in seen:
                raise SpineInputError(
                    f"{source} row {i}, columns upper_end/lower_end",
                    f"{c.upper_end}-{c.lower_end}",
                    f"curves that share no level ({level} is in row {seen[level]} too)",
                )
            seen[level] = i
    return curves


def read_curves(path: str | Path) -> tuple[Curve, ...]:
    """Curves from a ``.toml`` (``[[curve]]`` tables) or ``.csv`` file, checked."""
    path = Path(path)
    if path.suffix == ".toml":
        import tomllib

        try:
            data = tomllib.loads(path.read_text(encoding="utf-8"))
        except tomllib.TOMLDecodeError as exc:
            raise SpineInputError(str(path), str(exc), "a valid TOML file") from exc
        rows = data.get("curve", [])
        if set(data) - {"curve"} or not isinstance(rows, list):
            raise SpineInputError(f"{path} keys", sorted(data), "only [[curve]] tables")
    elif path.suffix == ".csv":
        with path.open(newline="", encoding="utf-8") as fh:
            rows = list(csv.DictReader(fh))
    else:
        raise SpineInputError("spine file", str(path), "a .toml or .csv file")
    return check_curves(rows, str(path))


def as_curves(spine: str | Path | Curve | Sequence[Curve] | None) -> tuple[Curve, ...]:
    """A file path, one curve or a sequence of curves, checked, as a tuple of curves."""
    if spine is None:
        return ()
    if isinstance(spine, (str, Path)):
        return read_curves(spine)
    if isinstance(spine, Curve):
        spine = [spine]
    rows = [{k: getattr(c, k) for k in COLUMNS} for c in spine]
    return check_curves(rows, "spine")


# --- the distribution rule ----------------------------------------------------------------------


def curve_shape(curve: Curve) -> tuple[dict[str, float], dict[str, float]]:
    """Unit-amplitude LB and AR per level (module docstring): LB sums to -sign over the curve,
    the apex's rotation is -sign (rotation towards the convexity; signs as the model's)."""
    n = len(curve.levels)
    lb = {level: -curve.sign / n for level in curve.levels}
    v = curve.vertebrae
    k = v.index(curve.apex)
    rot = {
        name: -curve.sign * (i / k if i <= k else (len(v) - 1 - i) / (len(v) - 1 - k))
        for i, name in enumerate(v)
    }
    ar = {level: rot[level.split("/")[0]] - rot[level.split("/")[1]] for level in curve.levels}
    return lb, ar


def _zxy(fe: float, lb: float, ar: float) -> np.ndarray:
    rz, rx = rotation_z(math.radians(fe)), rotation_x(math.radians(lb))
    return rz @ rx @ rotation_y(math.radians(ar))


def vertebra_rotations(
    segmental_deg: Mapping[str, float],
    sacral_slope_deg: float,
    lb_deg: Mapping[str, float],
    ar_deg: Mapping[str, float],
) -> dict[str, np.ndarray]:
    """Ground orientation of every vertebra's body frame that :func:`alignment.align` builds
    from these angles (pelvis without frontal or axial tilt): lumbar5 = Rz(-SS) Rzxy(L5/S1),
    then each vertebra = its inferior neighbour's times Rzxy(level)."""
    out = {}
    below = rotation_z(math.radians(-sacral_slope_deg))
    for v in ("L5", "L4", "L3", "L2", "L1", *(f"T{i}" for i in range(12, 0, -1))):
        inf = "S1" if v == "L5" else VERTEBRAE[VERTEBRAE.index(v) + 1]
        level = f"{v}/{inf}"
        below = below @ _zxy(segmental_deg[level], lb_deg.get(level, 0.0), ar_deg.get(level, 0.0))
        out[v] = below
    return out


#: the bodies of the vertebrae (and the one whose origin is the C7/T1 joint centre)
BODIES = {**{f"T{i}": f"thoracic{i}" for i in range(1, 13)},
          **{f"L{i}": f"lumbar{i}" for i in range(1, 6)}, "C7": "head_neck"}  # fmt: skip


def vertebra_offsets_m(model) -> dict[str, np.ndarray]:
    """Vertebra ("L5" ... "T1") -> the vector (m, in its own body frame) from its inferior joint
    centre (its body origin) to its superior one (the next body's origin; T1: C7/T1), measured
    on ``model`` (a :class:`~pedspine.model.Model`) at its neutral pose."""
    x = model.body_placements(model.pose())
    order = [*(f"L{i}" for i in range(5, 0, -1)), *(f"T{i}" for i in range(12, 0, -1)), "C7"]
    return {
        v: x[BODIES[v]][:3, :3].T @ (x[BODIES[up]][:3, 3] - x[BODIES[v]][:3, 3])
        for v, up in itertools.pairwise(order)
    }


def compensation_regions(curves: Sequence[Curve]) -> tuple[tuple[str, ...], tuple[str, ...]]:
    """(levels above every curve, levels below every curve), cranial to caudal: where the
    compensation bends (module docstring). The levels above are empty for a curve from T1."""
    top = min(VERTEBRAE.index(c.upper_end) for c in curves)
    bottom = max(VERTEBRAE.index(c.lower_end) for c in curves)
    chain = (*VERTEBRAE, "S1")
    above = tuple(f"{a}/{b}" for a, b in itertools.pairwise(chain[: top + 1]))
    below = tuple(f"{a}/{b}" for a, b in itertools.pairwise(chain[bottom:]))
    return above, below


def _angles(curves, amplitudes, base_lb, base_ar, compensation=()):
    lb, ar = dict(base_lb), dict(base_ar)
    for c, (a_lb, a_ar) in zip(curves, amplitudes, strict=True):
        unit_lb, unit_ar = curve_shape(c)
        for level in c.levels:
            lb[level] = lb.get(level, 0.0) + a_lb * unit_lb[level]
            ar[level] = ar.get(level, 0.0) + a_ar * unit_ar[level]
    for levels, total in compensation:
        for level in levels:
            lb[level] = lb.get(level, 0.0) + total / len(levels)
    return lb, ar


def c7_offset_m(rotations: Mapping[str, np.ndarray], offsets_m: Mapping[str, np.ndarray]) -> float:
    """Lateral (z) distance of the C7/T1 joint centre from the L5/S1 one (m, + right), for these
    vertebra orientations and :func:`vertebra_offsets_m`."""
    return float(sum((rotations[v] @ d)[2] for v, d in offsets_m.items()))


def _regions(curves, offsets_m):
    """The compensation's level groups (below first; above only if it exists), or none."""
    if offsets_m is None:
        return ()
    above, below = compensation_regions(curves)
    return tuple(r for r in (below, above) if r)


def _residual(x, curves, segmental_deg, ss_deg, base_lb, base_ar, offsets_m) -> np.ndarray:
    x = np.asarray(x, dtype=float)
    regions = _regions(curves, offsets_m)
    amplitudes = x[: 2 * len(curves)].reshape(len(curves), 2)
    compensation = tuple(zip(regions, x[2 * len(curves) :], strict=True))
    lb, ar = _angles(curves, amplitudes, base_lb, base_ar, compensation)
    rot = vertebra_rotations(segmental_deg, ss_deg, lb, ar)
    out = []
    for c in curves:
        cobb = toward_convexity(signed_cobb_deg(rot[c.upper_end], rot[c.lower_end]), c.convex_side)
        avr = toward_convexity(axial_rotation_deg(rot[c.apex]), c.convex_side)
        out += [cobb - c.cobb_deg, avr - c.apical_rotation_deg]
    if regions:  # the C7/T1 centre over the sacrum (in mm), then T1 level in the frontal plane
        out.append(1000.0 * c7_offset_m(rot, offsets_m))
    if len(regions) == 2:
        out.append(endplate_tilt_deg(rot["T1"]))
    return np.array(out)


def curve_offsets_deg(
    curves: Sequence[Curve],
    segmental_deg: Mapping[str, float],
    sacral_slope_deg: float,
    base_lb_deg: Mapping[str, float] | None = None,
    base_ar_deg: Mapping[str, float] | None = None,
    offsets_m: Mapping[str, np.ndarray] | None = None,
) -> dict[str, float]:
    """Alignment offsets (``"T8/T9.LB"``, ``"T8/T9.AR"`` -> deg) giving a model with the
    sagittal angles ``segmental_deg`` (FE per level, L5/S1 against the sacral endplate at
    ``sacral_slope_deg``) and any LB/AR it already has the given curves, as measured
    (module docstring). Zero for a straight spine (every Cobb angle and rotation 0).

    With ``offsets_m`` (:func:`vertebra_offsets_m` of a model of the child's size) the spine
    also **compensates** (module docstring): an equal share of lateral bending at every level
    below the curves and at every level above them, solved with the curves so that the C7/T1
    joint centre lies over the L5/S1 one and T1 is level in the frontal plane; those levels'
    ``.LB`` offsets are in the result too."""
    from scipy.optimize import fsolve

    base_lb, base_ar = dict(base_lb_deg or {}), dict(base_ar_deg or {})
    if not curves:
        return {}
    regions = _regions(curves, offsets_m)
    x0 = np.array([[c.cobb_deg, c.apical_rotation_deg] for c in curves], dtype=float).ravel()
    if np.any(x0 != 0):
        start = np.concatenate([x0, np.zeros(len(regions))])
        args = (tuple(curves), segmental_deg, sacral_slope_deg, base_lb, base_ar, offsets_m)
        x, _, _ok, msg = fsolve(_residual, start, args=args, xtol=1e-13, full_output=True)
        worst = float(np.max(np.abs(_residual(x, *args))))
        if worst > SOLVE_TOL_DEG:
            raise SpineInputError(
                "spine curves",
                [c.label() for c in curves],
                f"curves the model can show (off by {worst:.3g} deg: {msg})",
            )
    else:
        x = np.concatenate([x0, np.zeros(len(regions))])
    compensation = tuple(zip(regions, x[2 * len(curves) :], strict=True))
    lb, ar = _angles(curves, x[: 2 * len(curves)].reshape(len(curves), 2), {}, {}, compensation)
    out = {}
    for c in curves:
        for level in c.levels:
            out[f"{level}.LB"] = float(lb[level])
            out[f"{level}.AR"] = float(ar[level])
    for levels, _ in compensation:
        out.update({f"{level}.LB": float(lb[level]) for level in levels})
    return out
