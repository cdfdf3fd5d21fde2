"""The reference paper's validation studies (Schmid et al. 2020, 2.3), one module per study.

Each study module names its tasks (``TASKS``) and model ages (``AGES``, None: all) and has one
pure function ``table(records) -> DataFrame`` from records (a tidy records frame,
:func:`.records.records_frame`) to a tidy table (:data:`.common.STUDY_COLUMNS`):

* :mod:`.mtms`: maximal trunk muscle strength, exact and by 10 N steps, all 26 models;
* :mod:`.ldc`: lumbar disc compression with backpacks, 11-year-olds, % of standing;
* :mod:`.idp`: intradiscal pressure by the paper's equation (1), 18-year-olds;
* :mod:`.tma`: trunk muscle activity of the Schultz tasks, % of relaxed standing.

:mod:`.validate` runs them all (``pedspine validate``) and :mod:`.report` writes the figures,
tables and ``report.html``.
"""

from . import idp, ldc, mtms, tma
from .records import TaskError, record_rows, records_frame

#: the studies in report order
STUDIES = (mtms, ldc, idp, tma)

__all__ = ["STUDIES", "TaskError", "idp", "ldc", "mtms", "record_rows", "records_frame", "tma"]
