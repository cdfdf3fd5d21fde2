"""Errors of the viewer and of the features it waits for."""

from __future__ import annotations

from ..exceptions import PedspineError


class NotAvailableError(PedspineError):
    """A feature that needs a package or a part of pedspine this installation lacks.

    Attributes:
        feature: what was asked for, e.g. ``"the viewer"``.
        hint: how to get it.
    """

    def __init__(self, feature: str, problem: str, hint: str):
        self.feature = feature
        self.hint = hint
        super().__init__(f"{feature} {problem}; {hint}")


class ScreenshotError(PedspineError):
    """Headless Chromium did not write the screenshot (its exit status and last output)."""
