"""The reference paper's validation studies (Schmid et al. 2020, 2.3), one module per study.

Each study module names its tasks (``TASKS``) and model ages (``AGES``, None: all) and has one
pure function ``table(records) -> DataFrame`` from records (a tidy records frame,
:func:`.records.records_frame`) to a tidy table (:data:`.common.STUDY_COLUMNS`):

* :mod:`.mtms`: maximal trunk muscle strength, exact and by 10 N steps, all 26 models;
* :mod:`.ldc`: lumbar disc compression with backpacks, 11-year-olds, % of standing;
* :mod:`.idp`: intradiscal pressure by the paper's equation (1), 18-year-olds;
* :mod:`.tma`: trunk muscle activity of the Schultz tasks, % of relaxed standing;
* :mod:`.profile`: not one of the paper's: the compression profile of relaxed standing, all 17
  levels in body weights, 6-, 12- and 18-year-olds;
* :mod:`.scoliosis`: not one of the paper's: spinal loads and the convex/concave activation
  ratio at the apex of 12- and 15-year-old girls with thoracic curves of 0-60 deg and a
  thoracolumbar one (issue 21); a study with ``SEXES`` and ``spines()`` (models built per curve).

:mod:`.invivo` holds the public in vivo values and the paper's reported correlations, puts the
model beside each value and computes Pearson's r where values exist per task.

:mod:`.validate` runs them all (``pedspine validate``) and :mod:`.report` writes the figures,
tables and ``report.html``.
"""

from . import idp, ldc, mtms, profile, scoliosis, tma
from .records import TaskError, record_rows, records_frame

#: the studies in report order
STUDIES = (mtms, ldc, idp, tma, profile, scoliosis)

__all__ = [
    "STUDIES",
    "TaskError",
    "idp",
    "ldc",
    "mtms",
    "profile",
    "record_rows",
    "records_frame",
    "scoliosis",
    "tma",
]
