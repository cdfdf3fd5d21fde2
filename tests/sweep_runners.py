"""Case runners for the sweep tests, importable by worker processes and by the CLI
(``--runner sweep_runners:NAME`` with tests/ on PYTHONPATH). Outputs are simple functions of
the inputs, so the tests know them without running any model."""

from __future__ import annotations

import os
import time

from pedspine.exceptions import InvalidValueError
from pedspine.sweep import cache
from pedspine.sweep.records import Output

CALLS: list[str] = []  # case ids run in this process (in-process tests count them)


class Arithmetic:
    """``product = age x load_scale`` (unit 1) and ``age_years``; sleeps
    ``$SWEEP_TEST_DELAY_S`` seconds per case (0 by default) so that a CLI run can be killed
    mid-way."""

    name = "tests.sweep_runners:Arithmetic"

    def __call__(self, case):
        CALLS.append(case.case_id)
        delay = float(os.environ.get("SWEEP_TEST_DELAY_S", "0"))
        if delay:
            time.sleep(delay)
        scale = case.parameter("load_scale")
        return {"product": (case.age_years * scale, "1"), "age_years": (case.age_years, "yr")}


class FailsAboveOne(Arithmetic):
    """Raises for load_scale > 1, like a case whose model cannot be built."""

    name = "tests.sweep_runners:FailsAboveOne"

    def __call__(self, case):
        if case.parameter("load_scale") > 1:
            raise InvalidValueError("load_scale", case.parameter("load_scale"), "<= 1 (on purpose)")
        return super().__call__(case)


class CacheProbe:
    """Reports how many objects its worker's cache has built: one per model key, however many
    cases that worker ran."""

    name = "tests.sweep_runners:CacheProbe"

    def __call__(self, case):
        cache.cached(("probe", case.model_key), lambda: object())
        return [Output("builds", cache.builds(), "1"), Output("pid", os.getpid(), "1")]
