"""Write ``docs/api.md``: the API reference of everything in ``pedspine.__all__``.

For each public name: its signature, the first paragraph of its docstring and the docstring's
Args, Returns, Raises and Attributes sections as written (reST roles and double backticks
become Markdown code); for classes the same for each public method and property they define.
Sorted by kind (classes, functions, exceptions), then by name. ``tests/test_api_docs.py`` fails
when the file differs from :func:`render`.

    python scripts/make_api_docs.py [--out FILE]
"""

from __future__ import annotations

import argparse
import functools
import inspect
import re
import sys
from pathlib import Path

REPO = Path(__file__).resolve().parents[1]
OUT = REPO / "docs" / "api.md"
SECTIONS = ("Args", "Returns", "Raises", "Attributes")
_SECTION = re.compile(r"^(Args|Arguments|Returns|Raises|Attributes):\s*$")
_ROLE = re.compile(r":[a-z]+:`(~?)([^`]+)`")
_ENTRY = re.compile(r"^([A-Za-z_*][\w.*]*(?:, *[A-Za-z_*][\w.*]*)*)(?: \(([^)]*)\))?: (.*)$")
_ADDRESS = re.compile(r" at 0x[0-9a-fA-F]+")
MAX_SIGNATURE = 96
HEADER = """# API reference

Everything `pedspine` exports (`from pedspine import ...`), generated from the docstrings by
`python scripts/make_api_docs.py`; `tests/test_api_docs.py` fails when this file is out of date.
Do not edit it by hand. Signatures, first paragraphs and the Args, Returns, Raises and
Attributes sections are as the docstrings write them; the rest of each docstring and the
modules' own documentation are in the source and in [statics.md](statics.md).

`pedspine.__version__` is the package version (a string, also `pedspine --version`).
"""


def markdown(text: str) -> str:
    """reST roles (``:meth:`~a.b.c```) and double backticks as Markdown code spans."""

    def role(m: re.Match) -> str:
        target = m.group(2).lstrip(".")
        return f"`{target.rsplit('.', 1)[-1] if m.group(1) else target}`"

    return _ROLE.sub(role, text).replace("``", "`")


def split_docstring(doc: str | None) -> tuple[str, dict[str, list[str]]]:
    """(first paragraph on one line, {section: its lines as written, dedented})."""
    lines = inspect.cleandoc(doc or "").splitlines()
    first: list[str] = []
    for line in lines:
        if not line.strip() or _SECTION.match(line):
            break
        first.append(line.strip())
    sections: dict[str, list[str]] = {}
    current = None
    for line in lines:
        m = _SECTION.match(line)
        if m:
            current = "Args" if m.group(1) == "Arguments" else m.group(1)
            sections[current] = []
        elif current and (not line.strip() or line.startswith(" ")):
            if line.strip():
                sections[current].append(line)
        else:
            current = None
    return " ".join(first), {k: _dedent(v) for k, v in sections.items() if v}


def _dedent(lines: list[str]) -> list[str]:
    indent = min(len(s) - len(s.lstrip()) for s in lines)
    return [s[indent:] for s in lines]


def section_markdown(name: str, lines: list[str]) -> str:
    """A docstring section as a bold heading and a list of its entries (``name: text``,
    continuation lines joined); free text (a Returns section without names) as a paragraph."""
    entries: list[str] = []
    for line in lines:
        if line.startswith(" ") and entries:
            entries[-1] += " " + line.strip()
        else:
            entries.append(line.strip())
    items = []
    for entry in entries:
        m = _ENTRY.match(entry)
        if m and name != "Returns":
            kind = f" ({m.group(2)})" if m.group(2) else ""
            items.append(f"- `{m.group(1)}`{kind}: {markdown(m.group(3))}")
        else:
            items.append(markdown(entry))
    body = "\n".join(items) if all(i.startswith("- ") for i in items) else " ".join(items)
    return f"**{name}**\n\n{body}"


def _annotation(annotation: object) -> str:
    if isinstance(annotation, str):
        return annotation
    return inspect.formatannotation(annotation)


def format_parameters(signature: inspect.Signature, drop_first: bool = False) -> list[str]:
    """Parameters as written in a def (``/`` and ``*`` markers included)."""
    params = list(signature.parameters.values())[1 if drop_first else 0 :]
    out: list[str] = []
    star_done = False
    for i, p in enumerate(params):
        if p.kind is p.KEYWORD_ONLY and not star_done:
            out.append("*")
        star_done = star_done or p.kind in (p.KEYWORD_ONLY, p.VAR_POSITIONAL)
        text = {p.VAR_POSITIONAL: "*", p.VAR_KEYWORD: "**"}.get(p.kind, "") + p.name
        if p.annotation is not p.empty:
            text += f": {_annotation(p.annotation)}"
        if p.default is not p.empty:
            text += (" = " if p.annotation is not p.empty else "=") + repr(p.default)
        out.append(text)
        following = params[i + 1] if i + 1 < len(params) else None
        if p.kind is p.POSITIONAL_ONLY and (following is None or following.kind != p.kind):
            out.append("/")
    return out


def format_signature(prefix: str, signature: inspect.Signature, drop_first=False) -> str:
    """``prefix(params) -> return``, one parameter a line when it does not fit on one."""
    params = format_parameters(signature, drop_first)
    ret = signature.return_annotation
    tail = ")" if ret is signature.empty or ret in (None, "None") else f") -> {_annotation(ret)}"
    one_line = f"{prefix}({', '.join(params)}{tail}"
    if len(one_line) <= MAX_SIGNATURE:
        return _ADDRESS.sub("", one_line)
    lines = [f"{prefix}("] + [f"    {p}," for p in params] + [tail]
    return _ADDRESS.sub("", "\n".join(lines))


def _signature(obj) -> inspect.Signature | None:
    try:
        return inspect.signature(obj)
    except (TypeError, ValueError):  # builtin types (Exception subclasses without __init__)
        return None


def entry(heading: str, signature: str | None, doc: str | None, level: str, note: str = "") -> str:
    """One documented object: heading (``note`` after the name), signature block, first
    paragraph, sections."""
    first, sections = split_docstring(doc)
    parts = [f"{level} `{heading}`{note}"]
    if signature:
        parts.append(f"```\n{signature}\n```")
    if first:
        parts.append(markdown(first))
    parts += [section_markdown(s, sections[s]) for s in SECTIONS if s in sections]
    return "\n\n".join(parts)


def members(cls: type) -> list[str]:
    """A class's public methods and properties in definition order, each rendered."""
    out = []
    for name, raw in vars(cls).items():
        if name.startswith("_"):
            continue
        qual = f"{cls.__name__}.{name}"
        if isinstance(raw, property | functools.cached_property):
            func = raw.fget if isinstance(raw, property) else raw.func
            out.append(entry(qual, None, func.__doc__, "####", note=" (property)"))
        elif isinstance(raw, classmethod | staticmethod):
            sig = _signature(getattr(cls, name))
            text = format_signature(qual, sig) if sig else None
            out.append(entry(qual, text, raw.__func__.__doc__, "####"))
        elif inspect.isfunction(raw):
            text = format_signature(qual, inspect.signature(raw), drop_first=True)
            out.append(entry(qual, text, raw.__doc__, "####"))
    return out


def class_markdown(cls: type) -> str:
    """A class: its constructor's signature, its bases, its docstring, then its members."""
    bases = [b.__name__ for b in cls.__bases__ if b is not object]
    prefix = f"class {cls.__name__}"
    sig = _signature(cls)
    if sig is not None:
        text = format_signature(prefix, sig)
        note = f" ({', '.join(bases)})" if bases else ""
    else:
        text = prefix + (f"({', '.join(bases)})" if bases else "")
        note = ""
    return "\n\n".join([entry(cls.__name__, text, cls.__doc__, "###", note), *members(cls)])


def render() -> str:
    """The text of ``docs/api.md`` for the ``pedspine`` that is imported."""
    import pedspine

    names = sorted(n for n in pedspine.__all__ if not n.startswith("__"))
    objects = {n: getattr(pedspine, n) for n in names}
    errors = [n for n in names if inspect.isclass(objects[n]) and issubclass(objects[n], Exception)]
    classes = [n for n in names if inspect.isclass(objects[n]) and n not in errors]
    functions = [n for n in names if inspect.isfunction(objects[n])]
    parts = [HEADER.rstrip()]
    parts.append("## Classes\n\n" + "\n\n".join(class_markdown(objects[n]) for n in classes))
    parts.append(
        "## Functions\n\n"
        + "\n\n".join(
            entry(n, format_signature(n, inspect.signature(objects[n])), objects[n].__doc__, "###")
            for n in functions
        )
    )
    parts.append("## Exceptions\n\n" + "\n\n".join(class_markdown(objects[n]) for n in errors))
    return "\n\n".join(parts) + "\n"


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--out", type=Path, default=OUT, help="output file (default: docs/api.md)")
    args = parser.parse_args(argv)
    args.out.write_text(render(), encoding="utf-8")
    print(f"wrote {args.out}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
