"""Exceptions raised by pedspine.

Every error pedspine raises on purpose derives from :class:`PedspineError` and carries
the offending values as attributes, so callers can react to them programmatically.
"""

from __future__ import annotations

import difflib
import re
from collections.abc import Iterable


class PedspineError(Exception):
    """Base class of all pedspine errors."""


class OsimImportError(PedspineError):
    """An OpenSim model file cannot be imported.

    Attributes:
        path: the .osim file.
        element: the XML element tag at fault (e.g. ``"CustomJoint"``), if known.
        name: the ``name`` attribute of that element, if known.
    """

    def __init__(self, message: str, *, path: str = "", element: str = "", name: str = ""):
        where = ""
        if element or name:
            where = f" [{element or 'element'} '{name}']" if name else f" [{element}]"
        super().__init__(f"{path}{where}: {message}" if path else f"{where.strip()} {message}")
        self.path = path
        self.element = element
        self.name = name


class UnsupportedElementError(OsimImportError):
    """The model uses an OpenSim component or function type the importer does not handle."""


def plural(noun: str) -> str:
    """English plural of the last word of a noun ("body" -> "bodies", "muscle" -> "muscles")."""
    if noun.endswith("y") and noun[-2:-1] not in ("a", "e", "i", "o", "u"):
        return noun[:-1] + "ies"
    return noun + ("es" if noun.endswith(("s", "x", "ch", "sh")) else "s")


#: A model name of the form SEX_AGE as typed (``male_5``, ``Female-10.5``, ``girl 12``, ``f6``)
TYPED_SEX_AGE = re.compile(r"(female|male|girl|boy|f|m)[\s_:-]*(\d+(?:\.\d*)?)", re.IGNORECASE)
#: A known model name of the form SEX_AGE (``male_06`` ... ``female_18``)
KNOWN_SEX_AGE = re.compile(r"(female|male)_(\d+)")
SEX_ALIASES = {"f": "female", "girl": "female", "m": "male", "boy": "male"}


def closest_age_names(name: str, known: Iterable[str]) -> list[str]:
    """The known SEX_AGE names of the sex typed in ``name`` closest in age to it (two on a tie),
    when ``name`` reads as SEX_AGE: ``male_5`` -> ``["male_06"]``, ``female_10.5`` ->
    ``["female_10", "female_11"]``, ``male_20`` -> ``["male_18"]``; [] otherwise."""
    typed = TYPED_SEX_AGE.fullmatch(name.strip())
    if typed is None:
        return []
    sex = typed.group(1).lower()
    sex, age = SEX_ALIASES.get(sex, sex), float(typed.group(2))
    ages = {}
    for k in known:
        m = KNOWN_SEX_AGE.fullmatch(k)
        if m and m.group(1) == sex:
            ages[k] = int(m.group(2))
    if not ages:
        return []
    best = min(abs(a - age) for a in ages.values())
    return sorted((k for k, a in ages.items() if abs(a - age) == best), key=ages.__getitem__)


def close_names(name: str, known: list[str], n: int = 3) -> list[str]:
    """Up to ``n`` known names close to ``name`` (case-insensitive): for a model typed as SEX_AGE
    the shipped model of that sex closest in age (:func:`closest_age_names`); otherwise close
    matches first, then looser ones when there are none."""
    by_age = closest_age_names(str(name), known)
    if by_age:
        return by_age[:n]
    lowered = {k.lower(): k for k in known}
    for cutoff in (0.6, 0.45):
        found = difflib.get_close_matches(name.lower(), list(lowered), n=n, cutoff=cutoff)
        if found:
            return [lowered[f] for f in found]
    return []


def did_you_mean(name: str, known) -> str:
    """``"; did you mean 'a', 'b'?"`` with :func:`close_names` of ``name``, or ``""``."""
    close = close_names(str(name), list(known))
    return f"; did you mean {', '.join(map(repr, close))}?" if close else ""


class UnknownNameError(PedspineError, KeyError):
    """A name (coordinate, body, muscle, frame) that the model does not have.

    Attributes:
        kind: what sort of name it is (``"coordinate"``, ``"body"``...).
        name: the unknown name.
        suggestions: close matches among the known names.
    """

    def __init__(self, kind: str, name: str, known: Iterable[str]):
        known = list(known)
        self.kind = kind
        self.name = name
        self.suggestions = close_names(str(name), known)
        hint = (
            f"; did you mean {', '.join(repr(s) for s in self.suggestions)}?"
            if self.suggestions
            else ""
        )
        listing = ", ".join(known[:8]) + (", ..." if len(known) > 8 else "")
        msg = f"unknown {kind} {name!r}{hint} ({len(known)} {plural(kind)} known: {listing})"
        super().__init__(msg)

    def __str__(self) -> str:  # KeyError would otherwise print the repr of the message
        return self.args[0]


class InvalidValueError(PedspineError, ValueError):
    """A value is not finite, out of range or of the wrong shape.

    Attributes:
        what: the quantity at fault, e.g. ``"coordinate 'knee_angle_r'"``.
        value: the offending value.
        expected: what would have been accepted.
    """

    def __init__(self, what: str, value: object, expected: str):
        self.what = what
        self.value = value
        self.expected = expected
        super().__init__(f"{what} = {value!r} is invalid: expected {expected}")


class ImplausibleSizeError(InvalidValueError):
    """A subject's height or mass outside the plausible range for its age and sex (the WHO
    2007 growth reference with WHO's limits for biologically implausible values; see
    :mod:`pedspine.models.plausible`). Refused before any work; ``allow_unusual_size=True``
    (``load_model``) or ``allow_unusual_size = true`` (a sweep spec) builds it anyway.

    Attributes:
        what: ``"height_m"`` or ``"mass_kg"``.
        value: the offending value (m or kg).
        low, high: the plausible range, in the value's unit.
        unit: ``"m"`` or ``"kg"``.
        subject: who it is for, e.g. ``"a female of 10 years"``.
        basis: where the range comes from, e.g. ``"WHO 2007 height-for-age z-score from -6
            to +6"``.
        hint: what the mistake may be (``"did you give centimetres? ..."``), or ``""``.
        expected: the range and its basis in words.
    """

    def __init__(
        self,
        what: str,
        value: float,
        *,
        low: float,
        high: float,
        unit: str,
        subject: str,
        basis: str,
        hint: str = "",
    ):
        self.what = what
        self.value = value
        self.low = low
        self.high = high
        self.unit = unit
        self.subject = subject
        self.basis = basis
        self.hint = hint
        self.expected = f"{low:.3f} to {high:.3f} {unit} ({basis})"
        tail = f"; {hint}" if hint else ""
        message = (
            f"{what} = {value!r} is implausible for {subject}: expected {self.expected}{tail}"
            "; allow_unusual_size=True builds it anyway"
        )
        PedspineError.__init__(self, message)


class SidecarError(PedspineError):
    """A muscle-path sidecar file is malformed or does not match its URDF.

    Attributes:
        path: the sidecar file.
        location: JSON path of the offending entry (e.g. ``"muscles/3/path/0"``).
    """

    def __init__(self, message: str, *, path: str = "", location: str = ""):
        self.path = path
        self.location = location
        where = f" at {location}" if location else ""
        super().__init__(f"{path}{where}: {message}" if path else f"sidecar{where}: {message}")


class OutputPathError(PedspineError):
    """An output folder or file name that pedspine refuses or cannot write to.

    Attributes:
        what: the output at fault, e.g. ``"output folder"``.
        value: the offending path or name.
        problem: what is wrong with it.
        expected: what would be accepted.
    """

    def __init__(self, what: str, value: object, problem: str, expected: str):
        self.what = what
        self.value = value
        self.problem = problem
        self.expected = expected
        super().__init__(f"{what} {str(value)!r} {problem}: expected {expected}")


class ModelMismatchError(PedspineError):
    """URDF and sidecar disagree (a joint or link the sidecar names is missing)."""


class BuildError(PedspineError):
    """A built model fails one of the checks its build makes on itself.

    Attributes:
        model: the model being built.
        what: the quantity checked, e.g. ``"stature (m)"``.
        value: what the built model gives.
        expected: what it should give.
        tolerance: the accepted difference.
    """

    def __init__(self, model: str, what: str, value: float, expected: float, tolerance: float):
        self.model = model
        self.what = what
        self.value = value
        self.expected = expected
        self.tolerance = tolerance
        super().__init__(
            f"building {model}: {what} is {value!r}, expected {expected!r} within {tolerance!r}"
        )


class SymmetryError(PedspineError):
    """A model that cannot be made left-right symmetric (``load_model(..., symmetric=True)``,
    :mod:`pedspine.models.base.symmetric`), refused before it is built.

    Attributes:
        model: the model being made symmetric.
        element: what is at fault, e.g. ``"muscles ['DELT1']"``.
        problem: what is wrong with it.
        expected: what would have been accepted.
    """

    def __init__(self, model: str, element: str, problem: str, expected: str):
        self.model = model
        self.element = element
        self.problem = problem
        self.expected = expected
        super().__init__(
            f"making {model} left-right symmetric: {element}: {problem} (expected {expected})"
        )


class SweepSpecError(PedspineError, ValueError):
    """A sweep spec that is malformed or names an unknown knob, refused before any case runs.

    Attributes:
        key: the spec key at fault, dotted (e.g. ``"parameters.mms_N_per_cm2"``).
        problem: what is wrong with it.
        expected: what would have been accepted.
        suggestions: close known names, when the key itself is unknown.
    """

    def __init__(self, key: str, problem: str, expected: str, suggestions: Iterable[str] = ()):
        self.key = key
        self.problem = problem
        self.expected = expected
        self.suggestions = list(suggestions)
        hint = (
            f"; did you mean {', '.join(repr(s) for s in self.suggestions)}?"
            if self.suggestions
            else ""
        )
        super().__init__(f"sweep spec key {key!r}: {problem}{hint} (expected {expected})")


class MissingDependencyError(PedspineError, ImportError):
    """An optional dependency a feature needs is not installed.

    Attributes:
        package: the missing package (import name).
        feature: what needs it.
        install: the command that installs it.
    """

    def __init__(self, package: str, feature: str, install: str):
        self.package = package
        self.feature = feature
        self.install = install
        super().__init__(f"{feature} needs {package!r}, which is not installed: {install}")


class TaskFileError(PedspineError):
    """A task file (``tables/tasks/*.toml``) that does not parse or does not match its schema.

    Attributes:
        path: the task file.
        key: the offending key, dotted (``loads[0].force_N``), or ``""`` for the whole file.
        expected: what would have been accepted.
        value: the offending value (None when a key is missing).
    """

    def __init__(self, path: object, key: str, expected: str, value: object = None):
        self.path = path
        self.key = key
        self.expected = expected
        self.value = value
        where = f"key {key!r}" if key else "file"
        got = "" if value is None else f", got {value!r}"
        super().__init__(f"{path}: {where}: expected {expected}{got}")


class SchedulerError(PedspineError, ConnectionError):
    """A Dask scheduler address that is malformed or where no scheduler answers.

    Attributes:
        address: the address given (``--scheduler``).
        problem: what went wrong.
    """

    def __init__(self, address: str, problem: str):
        self.address = address
        self.problem = problem
        expected = (
            "the address of a running scheduler (the one `dask scheduler` prints, e.g. "
            "tcp://10.0.0.5:8786), or no --scheduler to run on this machine's cores"
        )
        super().__init__(f"Dask scheduler {address!r} {problem}: expected {expected}")


class SpineInputError(InvalidValueError):
    """A subject's spine description (curves of a scoliosis, :mod:`pedspine.models.scoliosis`)
    that is wrong, refused before any model is built.

    Attributes:
        what, value, expected: as :class:`InvalidValueError` (``what`` names the file, the
            row and the column, e.g. ``"spine.csv row 2, column cobb_deg"``).
        suggestions: close known names when a level or a side is unknown.
    """

    def __init__(self, what: str, value: object, expected: str, suggestions: Iterable[str] = ()):
        self.suggestions = list(suggestions)
        hint = (
            f" (did you mean {', '.join(repr(s) for s in self.suggestions)}?)"
            if self.suggestions
            else ""
        )
        super().__init__(what, value, expected + hint)


class MotionFileError(PedspineError, ValueError):
    """A motion-analysis file (.trc, .mot/.sto, ExternalLoads or set-up .xml) that cannot be
    used as it is: one line naming the file, the name at fault and what was expected.

    Attributes:
        path: the file.
        name: the column, marker, identifier, element or time range at fault.
        expected: what would have been accepted.
        suggestions: close matches among the names the file has.
    """

    def __init__(self, path: object, name: str, expected: str, suggestions: Iterable[str] = ()):
        self.path = str(path)
        self.name = name
        self.expected = expected
        self.suggestions = list(suggestions)
        hint = (
            f"; did you mean {', '.join(repr(s) for s in self.suggestions)}?"
            if self.suggestions
            else ""
        )
        super().__init__(f"{self.path}: {name}: expected {expected}{hint}")
