"""Muscle force capacity: the force a fully activated muscle can apply along its tendon.

As OpenSim's static optimisation with ``use_muscle_physiology`` (``calcInextensibleTendon
ActiveFiberForce(s, 1.0)``): a rigid tendon at its slack length, the fibre at constant
thickness (``l_f sin(alpha) = l_0 sin(alpha_0)``), the active force-length curve of the
muscle's own type at zero velocity, projected on the tendon:
``F = F_0 * f_L(l_f / l_0) * cos(alpha)``. Passive fibre forces are left out, as OpenSim's
static optimisation leaves them out. Without physiology the capacity is plain ``F_0``.
One exception follows OpenSim 4.6 to the letter: for DeGrooteFregly2016Muscle it reports the
active force along the fibre (without the cos(alpha) projection), and so does pedspine.

Active force-length curves (normalised fibre length -> multiplier):

* Thelen2003Muscle: ``exp(-(l - 1)^2 / KshapeActive)`` (Thelen 2003).
* DeGrooteFregly2016Muscle: the sum of three Gaussians of De Groote et al. (2016), widened by
  ``active_force_width_scale``.
* Millard2012EquilibriumMuscle: its quintic Bezier curve is not implemented yet; asking for
  physiology on such a muscle raises :class:`~pedspine.exceptions.UnsupportedModelError`.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from .exceptions import UnsupportedModelError
from .sidecar import MuscleSpec

#: Shape factor of Thelen's active force-length Gaussian when a model does not state it
#: (Thelen 2003, J Biomech Eng 125:70, gamma = 0.45; OpenSim's default).
THELEN_KSHAPE_ACTIVE_DEFAULT = 0.45
#: De Groote et al. (2016, Ann Biomed Eng 44:2922, supplement), active force-length curve:
#: (b1, b2, b3, b4) of each Gaussian b1 * exp(-0.5 (l - b2)^2 / (b3 + b4 l)^2), with b11 set so
#: that f(1) = 1, as OpenSim 4.6's DeGrooteFregly2016Muscle uses them (tests compare the curve
#: with OpenSim's calcActiveForceLengthMultiplier).
#: Limits OpenSim 4.6 applies (matched by the tests against calcInextensibleTendonActiveFiber
#: Force): a Thelen2003 fibre beyond the maximum pennation angle acos(0.1) produces no force
#: along the tendon; DeGrooteFregly2016 clamps the normalised fibre length to [0.2, 1.8].
THELEN_MIN_COS_PENNATION = 0.1
DE_GROOTE_NORM_FIBER_LENGTH_RANGE = (0.2, 1.8)
DE_GROOTE_2016_ACTIVE = (
    (0.8150671134243542, 1.055033428970575, 0.162384573599574, 0.063303448465465),
    (0.433004984392647, 0.716775413397760, -0.029947116970696, 0.200356847296188),
    (0.1, 1.0, 0.353553390593274, 0.0),
)


def thelen_active_force_length(norm_length: np.ndarray, kshape: np.ndarray) -> np.ndarray:
    return np.exp(-((norm_length - 1.0) ** 2) / kshape)


def de_groote_active_force_length(norm_length: np.ndarray, width_scale: np.ndarray) -> np.ndarray:
    x = (norm_length - 1.0) / width_scale + 1.0
    out = np.zeros_like(x)
    for b1, b2, b3, b4 in DE_GROOTE_2016_ACTIVE:
        out += b1 * np.exp(-0.5 * (x - b2) ** 2 / (b3 + b4 * x) ** 2)
    return out


class MuscleCapacity:
    """Vectorised force capacity of a set of muscles."""

    def __init__(self, muscles: Sequence[MuscleSpec], *, use_muscle_physiology: bool = True):
        self.use_muscle_physiology = use_muscle_physiology
        self.names = [m.name for m in muscles]
        self.f0_N = np.array([m.max_isometric_force_N for m in muscles])
        self.l0_m = np.array([m.optimal_fiber_length_m for m in muscles])
        self.lts_m = np.array([m.tendon_slack_length_m for m in muscles])
        self.height_m = self.l0_m * np.sin([m.pennation_angle_at_optimal_rad for m in muscles])
        types = [m.type for m in muscles]
        self._thelen = np.array([t == "Thelen2003Muscle" for t in types])
        self._degroote = np.array([t == "DeGrooteFregly2016Muscle" for t in types])
        millard = [m.name for m in muscles if m.type == "Millard2012EquilibriumMuscle"]
        if use_muscle_physiology and millard:
            raise UnsupportedModelError(
                f"muscle physiology is not implemented for Millard2012EquilibriumMuscle "
                f"({len(millard)} muscles, e.g. {millard[0]!r}); use use_muscle_physiology=False "
                "(capacity = max isometric force) for models with these muscles"
            )
        self._kshape = np.array(
            [m.properties.get("KshapeActive", THELEN_KSHAPE_ACTIVE_DEFAULT) for m in muscles]
        )
        self._width = np.array([m.properties.get("active_force_width_scale", 1.0) for m in muscles])

    def fiber_state(self, lengths_m: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """(fibre length m, cos pennation) with a rigid tendon at slack length."""
        along = np.maximum(np.asarray(lengths_m) - self.lts_m, 0.0)
        fiber = np.hypot(self.height_m, along)
        with np.errstate(invalid="ignore", divide="ignore"):
            cos_alpha = np.where(fiber > 0, along / fiber, 0.0)
        return fiber, cos_alpha

    def capacity_N(self, lengths_m: np.ndarray) -> np.ndarray:
        """(n_muscles,) force along the tendon at full activation (N)."""
        if not self.use_muscle_physiology:
            return self.f0_N.copy()
        fiber, cos_alpha = self.fiber_state(lengths_m)
        norm = fiber / self.l0_m
        fl = np.ones_like(norm)
        fl[self._thelen] = thelen_active_force_length(
            norm[self._thelen], self._kshape[self._thelen]
        )
        fl[self._thelen & (cos_alpha < THELEN_MIN_COS_PENNATION)] = 0.0
        lo, hi = DE_GROOTE_NORM_FIBER_LENGTH_RANGE
        fl[self._degroote] = de_groote_active_force_length(
            np.clip(norm[self._degroote], lo, hi), self._width[self._degroote]
        )
        # OpenSim 4.6's DeGrooteFregly2016Muscle reports its active force along the fibre
        # (no cos(alpha)) to static optimisation; pedspine does the same to match it.
        projection = np.where(self._degroote, 1.0, cos_alpha)
        return self.f0_N * fl * projection
