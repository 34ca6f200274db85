"""A griffe extension for the API reference: the package's docstrings are written
in reST (simple tables, ``:mod:`` roles, ``::`` literal blocks); mkdocstrings
renders Markdown. This turns those three into their Markdown forms before the
docstrings are rendered; everything else passes through unchanged."""

from __future__ import annotations

import re

from griffe import Extension

_BORDER = re.compile(r"^( *)(=+(?: +=+)+) *$")
_ROLE = re.compile(r":(?:mod|class|func|meth|data|attr|obj|exc):`~?([^`]+)`")


def _columns(border: str) -> list[tuple[int, int]]:
    """(start, end) of each column from a border line of ``=`` runs."""
    spans = [m.span() for m in re.finditer(r"=+", border)]
    return [(a, spans[i + 1][0] if i + 1 < len(spans) else 10 ** 6) for i, (a, _) in enumerate(spans)]


def _cells(line: str, cols: list[tuple[int, int]]) -> list[str]:
    return [line[a:b].strip() for a, b in cols]


def _table(lines: list[str]) -> list[str]:
    """A reST simple table (its lines, borders included) as a Markdown table."""
    indent = len(_BORDER.match(lines[0]).group(1))
    cols = _columns(lines[0][indent:])
    rows: list[list[str]] = []
    header_rows = 0
    for ln in lines[1:]:
        body = ln[indent:]
        if _BORDER.match(ln):
            header_rows = header_rows or len(rows)
            continue
        cells = _cells(body, cols)
        if rows and not cells[0] and any(cells[1:]):                  # a continuation line
            rows[-1] = [f"{a} {b}".strip() for a, b in zip(rows[-1], cells)]
        elif any(cells):
            rows.append(cells)
    if not rows:
        return lines
    header = rows[:header_rows] if header_rows else [rows[0]]
    head = [" ".join(c for c in col if c) for col in zip(*header)]
    body_rows = rows[len(header):]
    fmt = lambda cells: "| " + " | ".join(c.replace("|", "\\|") for c in cells) + " |"  # noqa: E731
    return ["", fmt(head), "|" + "---|" * len(head)] + [fmt(r) for r in body_rows] + [""]


def rest_to_markdown(text: str) -> str:
    lines = text.splitlines()
    out: list[str] = []
    i = 0
    while i < len(lines):
        if _BORDER.match(lines[i]):
            # a simple table: a border, header rows, a border, rows, a closing border
            j, borders = i + 1, 1
            while j < len(lines) and borders < 3:
                if _BORDER.match(lines[j]):
                    borders += 1
                j += 1
            if borders == 3:
                out.extend(_table(lines[i:j]))
                i = j
                continue
        out.append(lines[i])
        i += 1
    md = "\n".join(out)
    md = _ROLE.sub(lambda m: f"`{m.group(1)}`", md)
    return re.sub(r"(?m)(\S)::$", r"\1:", md)


class RestDocstrings(Extension):
    """Rewrite every docstring from reST's table, role and literal-block forms to Markdown."""

    def on_instance(self, *, obj, **kwargs) -> None:
        if obj.docstring is not None:
            obj.docstring.value = rest_to_markdown(obj.docstring.value)
