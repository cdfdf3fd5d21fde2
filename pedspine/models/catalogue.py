"""The shipped pediatric models: 13 ages x 2 sexes, built into ``urdf/pediatric/NAME/``.

Each folder holds ``NAME.urdf``, ``NAME.sidecar.json``, ``NAME.osim`` (the same model for
OpenSim 4.x), ``NAME.build_report.json``/``.txt``, ``NAME.card.md`` (the model card) and the
base models' ``LICENSE``. :func:`build_models` builds every model completely (in worker
processes) before writing it, and writes each folder all at once, so nothing half-written is
left; the files are deterministic (a test rebuilds one: up to rounding, over the shipped
files no byte changes).
"""

from __future__ import annotations

from collections.abc import Sequence
from concurrent.futures import ProcessPoolExecutor
from pathlib import Path

from ..data import urdf_dir
from ..exceptions import InvalidValueError
from ..osim.files import write_all_or_nothing
from .base.build import loaded
from .card import model_card, spine_section
from .paper_tables import AGES_YEARS, SEXES
from .pediatric import build_pediatric, model_name
from .recipe import check_sex, recipe_for

#: (sex, age) of every shipped pediatric model, in order
SHIPPED = tuple((sex, age) for sex in SEXES for age in AGES_YEARS)


def pediatric_dir() -> Path:
    return urdf_dir() / "pediatric"


def model_files_text(sex: str, age_years: float) -> tuple[str, dict[str, str]]:
    """(name, file name -> text) of one pediatric model, built in memory."""
    recipe = recipe_for(sex, age_years)
    build = build_pediatric(recipe)
    files = build.files()
    model = loaded(build.model)[0]
    files[f"{build.name}.card.md"] = model_card(model, files[f"{build.name}.urdf"], recipe)
    licence = urdf_dir() / "base" / f"adult_{sex}" / "LICENSE"
    files["LICENSE"] = licence.read_text(encoding="utf-8")
    return build.name, files


def subject_files_text(sex: str, age_years: float, **kwargs) -> tuple[str, dict[str, str]]:
    """(name, file name -> text) of the model :func:`~pedspine.load_model` builds for these
    arguments (``height_m``, ``mass_kg``, ``alignment_offset_deg``, ``allow_unusual_size``,
    ``spine``), with its model card (a spine given: the spine as measured back) and ``.osim``."""
    from .load import subject_recipe
    from .spine_input import as_spine

    recipe, name, _ = subject_recipe(sex, age_years, **kwargs)
    build = build_pediatric(recipe, name)
    files = build.files()
    model = build.loaded_model or loaded(build.model)[0]
    card = model_card(model, files[f"{name}.urdf"], recipe)
    if kwargs.get("spine") is not None:
        card += "\n" + spine_section(model, as_spine(kwargs["spine"]).curves)
    files[f"{name}.card.md"] = card
    licence = urdf_dir() / "base" / f"adult_{recipe.sex}" / "LICENSE"
    files["LICENSE"] = licence.read_text(encoding="utf-8")
    return name, files


def write_model(out_dir: str | Path, sex: str, age_years: float, **kwargs) -> Path:
    """Build the model :func:`~pedspine.load_model` builds for these arguments and write its
    files (URDF, sidecar, ``.osim``, build report, model card, licence) into
    ``out_dir/NAME/``, all or nothing; the folder. Every input is checked before any work."""
    name, files = subject_files_text(sex, age_years, **kwargs)
    folder = Path(out_dir) / name
    write_all_or_nothing(folder, files)
    return folder


def _build_one(case: tuple[str, int]) -> tuple[str, dict[str, str]]:
    return model_files_text(*case)


def build_models(
    out_dir: Path | None = None,
    cases: Sequence[tuple[str, int]] = SHIPPED,
    *,
    workers: int | None = None,
) -> list[Path]:
    """Build ``cases`` (default: all 26) into ``out_dir/NAME/``; returns the folders written.

    Each model folder is written as soon as its model is built (a long run keeps what it
    finished); ``workers`` processes build in parallel (default: one per core).
    """
    out_dir = pediatric_dir() if out_dir is None else Path(out_dir)
    written = []
    with ProcessPoolExecutor(max_workers=workers) as pool:
        for name, files in pool.map(_build_one, cases):
            write_all_or_nothing(out_dir / name, files)
            written.append(out_dir / name)
    return written


def parse_cases(text: str) -> list[tuple[str, int]]:
    """``"male:10,female:6"`` -> ``[("male", 10), ("female", 6)]`` (whole ages 6-18).

    Raises:
        InvalidValueError: an item that is not ``SEX:AGE``, an unknown sex or another age.
    """
    cases = []
    for item in (t.strip() for t in text.split(",")):
        sex, _, age = item.partition(":")
        if not age.strip().isdigit():
            raise InvalidValueError("model", item, "SEX:AGE with a whole age, e.g. male:10")
        sex, age_years = check_sex(sex.strip()), int(age)
        if age_years not in AGES_YEARS:
            raise InvalidValueError("age_years", age_years, f"a whole age {AGES_YEARS[0]}-18")
        cases.append((sex, age_years))
    return cases


def shipped_names() -> list[str]:
    return [model_name(sex, age) for sex, age in SHIPPED]
