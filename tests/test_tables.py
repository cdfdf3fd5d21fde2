"""tables/: transcribed from the reference paper, loaded through pedspine.data; the
conversions built on them."""

from __future__ import annotations

import numpy as np
import pytest
from conftest import REPO

from pedspine import data
from pedspine.exceptions import InvalidValueError, UnknownNameError
from pedspine.statics.disc_mechanics import (
    ForceDisplacementCurve,
    disc_height_change_m,
    endplate_area_m2,
    intradiscal_pressure_Pa,
)

PAPER = REPO.parent / "shared" / "reference" / "000_7345ba304787c34a.txt"


@pytest.mark.skipif(not PAPER.is_file(), reason=f"the reference paper is not at {PAPER}")
def test_endplate_areas_and_factor_are_the_papers():
    """§2.3.3: '17.4 cm$^2$ for L4 ... 9.6/7.7 cm$^2$ (males/females) for T10-11 and 7.1/5.7
    cm$^2$ for T7-8', and the correction factor 0.66 of eq. (1)."""
    text = PAPER.read_text()
    assert "17.4 cm$^2$ for L4" in text
    assert "9.6/7.7 cm$^2$ (males/females) for T10-11" in text
    assert "7.1/5.7 cm$^2$ for T7-8" in text
    assert "CSA_{Vert} \\times 0.66" in text
    areas = {(r["level"], r["sex"]): r["area_cm2"] for r in data.load_table("endplate_areas")}
    assert areas == {
        ("L4", "any"): 17.4,
        ("T10-T11", "male"): 9.6,
        ("T10-T11", "female"): 7.7,
        ("T7-T8", "male"): 7.1,
        ("T7-T8", "female"): 5.7,
    }
    assert data.constant("idp_correction_factor") == 0.66


def test_every_row_cites_a_source():
    for name in ("endplate_areas", "constants"):
        for row in data.load_table(name):
            assert str(row["source"]).strip(), f"{name}: row {row} has no source"


def test_intradiscal_pressure_formula():
    area = endplate_area_m2("L4", "female")
    assert area == pytest.approx(17.4e-4)
    assert intradiscal_pressure_Pa(1000.0, area) == pytest.approx(1000.0 / (17.4e-4 * 0.66))
    assert endplate_area_m2("T10-T11", "male") == pytest.approx(9.6e-4)
    assert np.allclose(intradiscal_pressure_Pa([0.0, 500.0], 1e-3, correction=1.0), [0, 5e5])


def test_bad_table_requests():
    with pytest.raises(UnknownNameError, match="'T1-T2'"):
        endplate_area_m2("T1-T2", "male")
    with pytest.raises(InvalidValueError, match="sex"):
        endplate_area_m2("L4", "boy")
    with pytest.raises(UnknownNameError, match="table"):
        data.load_table("markolf1972")
    with pytest.raises(InvalidValueError, match="area"):
        intradiscal_pressure_Pa(100.0, 0.0)


def test_disc_height_change_needs_a_cited_curve():
    curve = ForceDisplacementCurve(
        (0.0, 500.0, 1000.0), (0.0, 0.4e-3, 0.6e-3), "made up for this test only"
    )
    assert disc_height_change_m(750.0, curve) == pytest.approx(0.5e-3)
    with pytest.raises(InvalidValueError, match="within the curve's range"):
        disc_height_change_m(1500.0, curve)
    with pytest.raises(InvalidValueError, match="citation"):
        ForceDisplacementCurve((0.0, 1.0), (0.0, 1e-3), " ")
    with pytest.raises(TypeError):
        disc_height_change_m(100.0)  # type: ignore[call-arg]  # no curve ships
