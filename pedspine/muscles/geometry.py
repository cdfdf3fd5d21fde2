"""Batched muscle geometry: path lengths and moment arms of every muscle at a pose.

Moment arms are geometric, ``r = -dL/dq`` (m for rotational, dimensionless for translational
coordinates), for every muscle and independent coordinate. They come from Pinocchio frame
Jacobians of the bodies the paths attach to: a path point k on body b moves with
``J_k = Jv_b - [r_k]x Jw_b`` (``r_k`` from the body origin to the point, world axes), and
``dL/dq = sum_k c_k . J_k`` with ``c_k = u_in - u_out`` the unit vectors of the segments that end
and start at k. Grouping the points of a muscle by body gives one spatial force per
(muscle, body) pair, ``w = [sum c_k; sum r_k x c_k]``, and ``dL/dq = sum_b w_b . J_b``,
evaluated only on the pattern's entries (each a short sum over the muscle's pairs whose body
the coordinate moves, precomputed as flat index arrays).
Moving points add ``c_k . R_b dloc/dq`` on their own coordinate; mimic joints are folded into
their independent coordinate by Pinocchio, and Pinocchio's q is mapped to the coordinates
(``q_pin = multiplier * q + offset``).

The matrix is returned as ``scipy.sparse.csr_matrix`` (muscles x coordinates) whose pattern
follows the skeleton: a muscle has entries only on the coordinates between the bodies it
attaches to (those that move some but not all of its points), plus the coordinates that drive
its moving points.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import scipy.sparse as sp

from ..model import Model, _import_pinocchio


@dataclass(frozen=True)
class MuscleGeometryState:
    """Muscle geometry at one pose.

    Attributes:
        lengths_m: (n_muscles,) path lengths.
        moment_arms: sparse (n_muscles, n_coordinates) ``-dL/dq``, columns in
            ``model.independent_coordinates`` order (m or m/m).
        points_in_ground_m: (n_points,) x 3 all path points (inactive ones included).
        active: (n_points,) which points are part of the paths at this pose.
    """

    lengths_m: np.ndarray
    moment_arms: sp.csr_matrix
    points_in_ground_m: np.ndarray
    active: np.ndarray


class MuscleGeometry:
    """Precomputed path-point layout of a model; :meth:`at` evaluates a pose."""

    def __init__(self, model: Model):
        pin = _import_pinocchio()
        self.model = model
        pm = model.pin_model
        muscles = model.sidecar.muscles
        self.n_muscles = len(muscles)
        self.coordinates = model.independent_coordinates
        col = {c: i for i, c in enumerate(self.coordinates)}
        self.n_coordinates = len(self.coordinates)
        # Pinocchio velocity index -> coordinate column and the q_pin multiplier
        self._v_to_col = np.empty(pm.nv, dtype=int)
        self._col_to_v = np.empty(pm.nv, dtype=int)
        self._col_scale = np.empty(pm.nv)  # dq_pin / dq of each coordinate column
        for c in self.coordinates:
            spec = model.coordinates[c]
            v = pm.joints[pm.getJointId(spec.pinocchio.name)].idx_v
            self._v_to_col[v] = col[c]
            self._col_to_v[col[c]] = v
            self._col_scale[col[c]] = spec.pinocchio.multiplier
        self._col = col

        bodies = sorted({p.link for m in muscles for p in m.path})
        self.bodies = bodies
        self._frame_ids = [model.body_frame_id(b) for b in bodies]
        body_index = {b: i for i, b in enumerate(bodies)}

        muscle_of, body_of, loc, kinds = [], [], [], []
        conditional: list[tuple[int, str, float, float]] = []
        self._moving: list[tuple[int, object]] = []
        for mi, m in enumerate(muscles):
            for p in m.path:
                k = len(muscle_of)
                muscle_of.append(mi)
                body_of.append(body_index[p.link])
                loc.append(p.location_m if p.location_m is not None else np.zeros(3))
                kinds.append(p.kind)
                if p.kind == "conditional":
                    lo, hi = p.active_range_si
                    conditional.append((k, p.coordinate, lo, hi))
                elif p.kind == "moving":
                    self._moving.append((k, p))
        names = [c.name for c in model.sidecar.coordinates]
        self._cond_point = np.array([k for k, *_ in conditional], dtype=int)
        self._cond_coord = np.array([names.index(c) for _, c, _, _ in conditional], dtype=int)
        self._cond_lo = np.array([lo for *_, lo, _ in conditional])
        self._cond_hi = np.array([hi for *_, hi in conditional])
        self._muscle_of = np.array(muscle_of, dtype=int)
        self._body_of = np.array(body_of, dtype=int)
        self._loc = np.array(loc, dtype=float).reshape(-1, 3)
        # (muscle, body) pairs: one spatial force each
        pairs = sorted(set(zip(self._muscle_of.tolist(), self._body_of.tolist(), strict=True)))
        pair_index = {p: i for i, p in enumerate(pairs)}
        pair_of_point = [pair_index[(m, b)] for m, b in zip(muscle_of, body_of, strict=True)]
        n_points, n_pairs = len(muscle_of), len(pairs)
        self._point_to_pair = sp.csr_matrix(
            (np.ones(n_points), (pair_of_point, np.arange(n_points))), shape=(n_pairs, n_points)
        )
        # the skeleton's pattern: coordinates that move some but not all of a muscle's bodies
        dofs_of_body = []
        for f in self._frame_ids:
            joint = pm.frames[f].parentJoint
            support = [j for j in pm.supports[joint] if j > 0]
            dofs_of_body.append(
                {
                    int(self._v_to_col[pm.joints[j].idx_v])
                    for j in support
                    if pm.joints[j].idx_v >= 0
                }
            )
        rows, cols = [], []
        for mi, m in enumerate(muscles):
            sets = [dofs_of_body[body_index[b]] for b in {p.link for p in m.path}]
            crossed = set.union(*sets) - set.intersection(*sets)
            for p in m.path:
                if p.kind == "moving":
                    for c in p.coordinates:
                        crossed |= {col[x] for x in self._independent_of(c) if x in col}
            for c in sorted(crossed):
                rows.append(mi)
                cols.append(c)
        self._pattern_rows = np.array(rows, dtype=int)
        self._pattern_cols = np.array(cols, dtype=int)
        pattern = sp.csr_matrix(
            (np.arange(len(rows), dtype=float), (rows, cols)),
            shape=(self.n_muscles, self.n_coordinates),
        )
        self._csr_indptr = pattern.indptr
        self._csr_indices = pattern.indices
        self._csr_order = pattern.data.astype(int)  # position in (rows, cols) of each entry
        self._pattern_entry = {(r, c): e for e, (r, c) in enumerate(zip(rows, cols, strict=True))}
        # each pattern entry (muscle, coordinate) sums w_pair . J_body[:, coordinate] over the
        # muscle's (muscle, body) pairs whose body the coordinate moves: flattened here
        entry, pair_ix, body_ix, coord_ix = [], [], [], []
        for pi, (mi, bi) in enumerate(pairs):
            for c in dofs_of_body[bi]:
                e = self._pattern_entry.get((mi, c))
                if e is not None:
                    entry.append(e)
                    pair_ix.append(pi)
                    body_ix.append(bi)
                    coord_ix.append(c)
        self._sum_entry = np.array(entry, dtype=int)
        self._sum_pair = np.array(pair_ix, dtype=int)
        # flat index into the (bodies, 6, nv) Jacobian stack of each term's 6 components, and
        # the coordinate's dq_pin/dq
        v_of = self._col_to_v[np.array(coord_ix, dtype=int)]
        self._sum_flat = (np.array(body_ix, dtype=int)[:, None] * 6 + np.arange(6)) * pm.nv + v_of[
            :, None
        ]
        self._sum_scale = self._col_scale[np.array(coord_ix, dtype=int)]
        self._data = pm.createData()
        self._pin = pin

    @property
    def point_muscle_index(self) -> np.ndarray:
        """(n_points,) index of the muscle each path point belongs to (points in path order)."""
        return self._muscle_of

    @property
    def point_body_index(self) -> np.ndarray:
        """(n_points,) index into ``bodies`` of the body each path point is fixed to."""
        return self._body_of

    @property
    def body_frame_ids(self) -> list[int]:
        """Pinocchio frame ids of ``bodies``."""
        return self._frame_ids

    def to_coordinate_columns(self, jac_pin: np.ndarray) -> np.ndarray:
        """Columns of a Jacobian w.r.t. Pinocchio's v, reordered and scaled to the
        coordinates (``model.independent_coordinates`` order)."""
        return jac_pin[..., self._col_to_v] * self._col_scale

    def _independent_of(self, coordinate: str) -> list[str]:
        c = self.model.coordinates[coordinate]
        if c.coupling is not None:
            return [c.coupling[0]]
        return [] if c.locked else [coordinate]

    def _moving_derivative(self, coordinate: str, values: dict[str, float]) -> tuple[str, float]:
        """(independent coordinate, d coordinate / d independent) of a moving point's input."""
        c = self.model.coordinates[coordinate]
        if c.coupling is not None:
            return c.coupling[0], c.coupling[1]
        return coordinate, 1.0

    def at(self, q: np.ndarray, *, with_moment_arms: bool = True) -> MuscleGeometryState:
        """Lengths (and moment arms) at Pinocchio configuration q."""
        pin = self._pin
        pm, data = self.model.pin_model, self._data
        q = np.asarray(q, dtype=float)
        vector = self.model.coordinate_vector(q)
        values = None  # the dict form, only where moving points need it
        if with_moment_arms:
            pin.computeJointJacobians(pm, data, q)
        else:
            pin.forwardKinematics(pm, data, q)
        rot = np.empty((len(self._frame_ids), 3, 3))
        org = np.empty((len(self._frame_ids), 3))
        jac = np.empty((len(self._frame_ids), 6, pm.nv)) if with_moment_arms else None
        lwa = pin.ReferenceFrame.LOCAL_WORLD_ALIGNED
        for i, f in enumerate(self._frame_ids):
            placement = pin.updateFramePlacement(pm, data, f)
            rot[i] = placement.rotation
            org[i] = placement.translation
            if with_moment_arms:
                jac[i] = pin.getFrameJacobian(pm, data, f, lwa)

        loc = self._loc.copy()
        dloc: dict[int, list[tuple[str, np.ndarray]]] = {}
        if self._moving:
            values = dict(zip(self.model.coordinates, vector.tolist(), strict=True))
        for k, p in self._moving:
            loc_k, derivs = _moving_location(p, values)
            loc[k] = loc_k
            dloc[k] = derivs
        b = self._body_of
        r = np.einsum("kij,kj->ki", rot[b], loc)  # body origin -> point, world axes
        points = r + org[b]
        active = np.ones(len(points), dtype=bool)
        cv = vector[self._cond_coord]
        active[self._cond_point] = (self._cond_lo <= cv) & (cv <= self._cond_hi)

        idx = np.flatnonzero(active)
        same = self._muscle_of[idx[1:]] == self._muscle_of[idx[:-1]]
        start, end = idx[:-1][same], idx[1:][same]
        d = points[end] - points[start]
        seg_len = np.linalg.norm(d, axis=1)
        lengths = np.bincount(self._muscle_of[start], weights=seg_len, minlength=self.n_muscles)
        if not with_moment_arms:
            empty = sp.csr_matrix((self.n_muscles, self.n_coordinates))
            return MuscleGeometryState(lengths, empty, points, active)

        u = d / seg_len[:, None]
        n = len(points)
        c = np.stack(
            [np.bincount(end, u[:, j], n) - np.bincount(start, u[:, j], n) for j in range(3)],
            axis=1,
        )
        w = self._point_to_pair @ np.hstack([c, np.cross(r, c)])  # (pairs, 6)
        # dL/dq entries: w_pair . J_body[:, v] per term, scaled from Pinocchio's q to the
        # coordinates, summed into the pattern's entries
        terms = np.einsum(
            "ij,ij->i",
            np.take(w, self._sum_pair, axis=0),
            np.take(jac.ravel(), self._sum_flat),
        )
        terms *= self._sum_scale
        dl = np.bincount(self._sum_entry, weights=terms, minlength=len(self._pattern_rows))
        col = self._col
        for k, derivs in dloc.items():
            if not active[k]:
                continue
            m = self._muscle_of[k]
            for coordinate, dloc_dc in derivs:
                ind, scale = self._moving_derivative(coordinate, values)
                if ind in col:
                    e = self._pattern_entry[(int(m), col[ind])]
                    dl[e] += scale * float(c[k] @ (rot[b[k]] @ dloc_dc))
        values_sparse = -dl[self._csr_order]
        arms = sp.csr_matrix(
            (values_sparse, self._csr_indices, self._csr_indptr),
            shape=(self.n_muscles, self.n_coordinates),
        )
        return MuscleGeometryState(lengths, arms, points, active)


def _moving_location(p, values: dict[str, float]):
    """Location in the link frame of a moving point and its partial derivatives."""
    xyz = np.array(
        [float(f.value(values[cn])) for f, cn in zip(p.functions, p.coordinates, strict=True)]
    )
    derivs: dict[str, np.ndarray] = {}
    for axis, (f, cn) in enumerate(zip(p.functions, p.coordinates, strict=True)):
        e = np.zeros(3)
        e[axis] = float(f.derivative(values[cn]))
        derivs[cn] = derivs.get(cn, np.zeros(3)) + e
    if p.frame_rotation is not None:
        xyz = p.frame_rotation @ xyz + p.frame_translation_m
        derivs = {k: p.frame_rotation @ v for k, v in derivs.items()}
    return xyz, list(derivs.items())
