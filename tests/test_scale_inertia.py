"""The ``"mass_length2"`` inertia rule (pedspine.osim.scale.length2_inertia) by physical
invariants: a uniform solid cylinder scaled along its axes is the cylinder of the scaled
dimensions, whose inertia is written here in closed form (m r^2 / 2 about the axis,
m (3 r^2 + L^2) / 12 across it); one factor scales every element by m_new / m_old * s^2.
The comparison with OpenSim's own Model::scale is tests/test_motion_scale.py (per_axis)."""

from __future__ import annotations

import numpy as np
import pytest

from pedspine.osim.scale import length2_inertia

INERTIA_REL_TOL = 1e-12


def cylinder_inertia(mass_kg: float, radius_m: float, length_m: float, axis: int) -> np.ndarray:
    """A uniform solid cylinder's inertia about its centre, its long axis along ``axis``."""
    across = mass_kg * (3.0 * radius_m**2 + length_m**2) / 12.0
    out = np.diag([across] * 3)
    out[axis, axis] = 0.5 * mass_kg * radius_m**2
    return out


@pytest.mark.parametrize("axis", [0, 1, 2])
def test_a_cylinder_stretched_along_its_axis_is_the_longer_cylinder(axis):
    before = cylinder_inertia(2.0, 0.04, 0.40, axis)
    f = np.ones(3)
    f[axis] = 1.25
    got = length2_inertia(before, 2.0, 2.5, f)
    expected = cylinder_inertia(2.5, 0.04, 0.50, axis)
    assert np.allclose(got, expected, rtol=INERTIA_REL_TOL, atol=0), (
        f"cylinder along axis {axis} stretched 1.25x: {np.diag(got)} vs {np.diag(expected)}"
    )


def test_a_cylinder_widened_across_its_axis_is_the_wider_cylinder():
    before = cylinder_inertia(3.0, 0.05, 0.30, 1)
    got = length2_inertia(before, 3.0, 3.0 * 1.2**2, (1.2, 1.0, 1.2))
    expected = cylinder_inertia(3.0 * 1.2**2, 0.06, 0.30, 1)
    assert np.allclose(got, expected, rtol=INERTIA_REL_TOL, atol=0), (
        f"cylinder along y widened 1.2x: {np.diag(got)} vs {np.diag(expected)}"
    )


def test_one_factor_scales_every_element_by_mass_ratio_and_length_squared():
    inertia = np.array([[0.3, 0.01, -0.02], [0.01, 0.2, 0.005], [-0.02, 0.005, 0.1]])
    got = length2_inertia(inertia, 4.0, 5.0, 1.1)
    assert np.allclose(got, inertia * 5.0 / 4.0 * 1.21, rtol=INERTIA_REL_TOL, atol=0)


def test_products_of_inertia_scale_by_their_two_axes():
    inertia = cylinder_inertia(2.0, 0.04, 0.40, 1)
    inertia[0, 1] = inertia[1, 0] = 1e-4
    inertia[1, 2] = inertia[2, 1] = -2e-4
    f = np.array([1.1, 0.9, 1.3])
    got = length2_inertia(inertia, 2.0, 2.0, f)
    assert got[0, 1] == pytest.approx(1e-4 * 1.1 * 0.9, rel=INERTIA_REL_TOL)
    assert got[1, 2] == pytest.approx(-2e-4 * 0.9 * 1.3, rel=INERTIA_REL_TOL)
    assert np.allclose(got, got.T, rtol=0, atol=0), "the scaled inertia is symmetric"


def test_a_massless_body_has_no_inertia():
    assert not length2_inertia(np.eye(3) * 0.1, 1.0, 0.0, (1.1, 1.0, 1.0)).any()
